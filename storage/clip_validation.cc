#include "storage/clip_validation.h"

#include <algorithm>

#include "storage/content_id.h"

namespace motiondb {

namespace {
bool IsTagKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}
}  // namespace

Status ValidateClipName(std::string_view name) {
  if (name.empty() || name.size() > kMaxClipNameBytes || name.find('\0') != std::string::npos) {
    return InvalidArgument("clip name must be 1-" + std::to_string(kMaxClipNameBytes) +
                           " bytes without NUL");
  }
  return Status::Ok();
}

Status ValidateTagKey(std::string_view key) {
  if (key.empty() || key.size() > kMaxTagKeyBytes ||
      !std::all_of(key.begin(), key.end(), IsTagKeyChar)) {
    return InvalidArgument("tag key \"" + std::string(key.substr(0, 80)) +
                           "\" must be 1-64 characters of A-Z a-z 0-9 _ . -");
  }
  return Status::Ok();
}

Status ValidateTags(const Tags& tags) {
  if (tags.size() > kMaxTagsPerClip) {
    return InvalidArgument("a clip may have at most " + std::to_string(kMaxTagsPerClip) +
                           " tags, got " + std::to_string(tags.size()));
  }
  for (const auto& [k, v] : tags) {
    MOTIONDB_RETURN_IF_ERROR(ValidateTagKey(k));
    if (v.size() > kMaxTagValueBytes || v.find('\0') != std::string::npos) {
      return InvalidArgument("tag \"" + k + "\": value must be at most " +
                             std::to_string(kMaxTagValueBytes) + " bytes without NUL");
    }
  }
  return Status::Ok();
}

Status ValidateClipId(std::string_view id) {
  if (!IsWellFormedId(id)) {
    return InvalidArgument("clip id must be 64 lowercase hex digits (SHA-256), got \"" +
                           std::string(id.substr(0, 80)) + "\"");
  }
  return Status::Ok();
}

Status ValidateSignatureFor(const Signature& s, int joints, int frames) {
  const auto n = static_cast<std::size_t>(joints);
  if (s.joint_names.size() != n || s.joints.size() != n) {
    return InvalidArgument("signature describes " + std::to_string(s.joint_names.size()) +
                           " joints, the clip has " + std::to_string(joints));
  }
  if (s.frames != frames) {
    return InvalidArgument("signature describes " + std::to_string(s.frames) +
                           " frames, the clip has " + std::to_string(frames));
  }
  if (!s.mapping.canonical.empty() && s.mapping.canonical.size() != n) {
    return InvalidArgument("signature's canonical mapping does not have one name per joint");
  }
  if (s.grouping.clusters.empty() || s.grouping.clusters.front().joints.empty()) {
    return InvalidArgument("signature has no major group");
  }
  for (const Cluster& c : s.grouping.clusters) {
    for (int j : c.joints) {
      if (j < 0 || j >= joints)
        return InvalidArgument("signature cluster names joint out of range");
    }
  }
  return Status::Ok();
}

Status ValidateClipIdPrefix(std::string_view prefix) {
  const bool hex = std::all_of(prefix.begin(), prefix.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
  });
  if (prefix.empty() || prefix.size() > 64 || !hex) {
    return InvalidArgument("clip id prefix must be 1 to 64 lowercase hex digits, got \"" +
                           std::string(prefix.substr(0, 80)) + "\"");
  }
  return Status::Ok();
}

Status ValidateLookupLimit(int limit) {
  if (limit < 1) return InvalidArgument("lookup limit must be >= 1");
  return Status::Ok();
}

}  // namespace motiondb
