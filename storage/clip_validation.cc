#include "storage/clip_validation.h"

#include <algorithm>
#include <cmath>

#include "storage/byte_io.h"
#include "storage/content_id.h"
#include "storage/motion_codec.h"
#include "storage/schema.h"
#include "storage/signature_codec.h"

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

std::string EncodeNameList(const std::vector<std::string>& names) {
  ByteWriter w;
  w.U32(static_cast<std::uint32_t>(names.size()));
  for (const std::string& n : names) w.Str(n);
  return w.Take();
}

Result<std::vector<std::string>> DecodeNameList(std::string_view blob) {
  ByteReader r(blob);
  std::vector<std::string> names(r.Count(4));
  for (std::string& n : names) n = r.Str();
  if (!r.ok() || !r.AtEnd()) return Internal("corrupt canonical-name blob");
  return names;
}

std::string PrefixUpperBound(std::string prefix) {
  while (!prefix.empty() && static_cast<unsigned char>(prefix.back()) == 0xff) prefix.pop_back();
  if (!prefix.empty())
    prefix.back() = static_cast<char>(static_cast<unsigned char>(prefix.back()) + 1);
  return prefix;
}

EncodedSignature EncodeForStorage(const Signature& s) {
  EncodedSignature e;
  e.settings = SignatureSettings::Of(s).Key();
  e.data = EncodeSignature(s);
  e.features = EncodeFeatures(s.features);
  e.major_key = MajorNameKey(s);
  e.canonical_key = MajorCanonicalKey(s);
  const Cluster& major = s.grouping.clusters.front();
  e.major_count = static_cast<int>(major.joints.size());
  e.ec = major.energy;
  e.sigma = major.stddev;
  return e;
}

Result<ListClipsQuery> PlanListClips(const ListClipsRequest& request, const PageTokenCodec& tokens,
                                     std::string_view columns,
                                     const std::function<std::string(int)>& placeholder) {
  constexpr int kDefaultPageSize = 100;
  constexpr int kMaxPageSize = 1000;
  if (request.page_size < 0) return InvalidArgument("page_size must be >= 0");
  for (const auto& [k, v] : request.filter.tags) MOTIONDB_RETURN_IF_ERROR(ValidateTagKey(k));
  ListClipsQuery q;
  q.page_size =
      request.page_size == 0 ? kDefaultPageSize : std::min(request.page_size, kMaxPageSize);
  auto bind = [&q, &placeholder](std::string value, bool bytes) {
    q.params.push_back({std::move(value), bytes});
    return placeholder(static_cast<int>(q.params.size()));
  };
  // The SQL text depends only on which conditions are present; every value is bound.
  q.sql = "SELECT " + std::string(columns) + " FROM clips c WHERE true";
  const std::string& prefix = request.filter.name_prefix;
  if (!prefix.empty()) {
    q.sql += " AND c.name >= " + bind(prefix, true);
    const std::string upper = PrefixUpperBound(prefix);
    if (!upper.empty()) q.sql += " AND c.name < " + bind(upper, true);
  }
  if (!request.page_token.empty()) {
    Result<PagePosition> after = tokens.Parse(request.page_token, request.filter);
    if (!after.ok()) return after.status();
    q.sql += " AND (c.name, c.id) > (" + bind(after->name, true);
    q.sql += ", " + bind(after->id, false) + ")";
  }
  for (const auto& [k, v] : request.filter.tags) {
    q.sql += " AND EXISTS (SELECT 1 FROM clip_tags t WHERE t.clip_id = c.id AND t.key = " +
             bind(k, false);
    q.sql += " AND t.value = " + bind(v, true) + ")";
  }
  q.sql += " ORDER BY c.name, c.id LIMIT " + placeholder(static_cast<int>(q.params.size()) + 1);
  return q;
}

Result<PaperQuery> PlanPaperQuery(const Signature& query, MajorMatch match,
                                  std::optional<int> limit) {
  if (limit && *limit < 0) return InvalidArgument("limit must be >= 0");
  if (query.grouping.clusters.empty() || query.grouping.clusters.front().joints.empty()) {
    return InvalidArgument("query signature has no major group");
  }
  const Cluster& major = query.grouping.clusters.front();
  PaperQuery q;
  q.ec = major.energy;
  q.sigma = major.stddev;
  if (!std::isfinite(q.ec) || !std::isfinite(q.sigma) || q.sigma < 0) {
    return InvalidArgument("query signature's major group energy or spread is not finite");
  }
  q.limit = limit;
  if (limit != 0) {  // nullopt or positive
    q.key = match == MajorMatch::kNames ? MajorNameKey(query) : MajorCanonicalKey(query);
  }
  return q;
}

std::optional<double> PaperQuery::Delta(double other_ec, double other_sigma) const {
  const double delta = std::fabs(other_ec - ec);
  if (delta <= std::min(sigma, other_sigma)) return delta;
  return std::nullopt;
}

bool PaperQuery::Keep(std::string clip_id, std::string name, double other_ec, double other_sigma,
                      std::vector<PaperCandidate>& out) const {
  const std::optional<double> delta = Delta(other_ec, other_sigma);
  if (delta) out.push_back({std::move(clip_id), std::move(name), *delta});
  return delta.has_value();
}

void PaperQuery::Finish(std::vector<PaperCandidate>& candidates) const {
  std::sort(
      candidates.begin(), candidates.end(), [](const PaperCandidate& a, const PaperCandidate& b) {
        return a.delta_energy != b.delta_energy ? a.delta_energy < b.delta_energy : a.id < b.id;
      });
  if (limit && candidates.size() > static_cast<std::size_t>(*limit)) {
    candidates.resize(*limit);
  }
}

Result<PreparedClip> PrepareClip(const NewClip& in,
                                 const std::function<bool(const std::string&)>& encode_source) {
  MOTIONDB_RETURN_IF_ERROR(ValidateClipName(in.name));
  MOTIONDB_RETURN_IF_ERROR(ValidateTags(in.tags));
  const Skeleton& skeleton = in.clip.skeleton;
  const Motion& motion = in.clip.motion;
  if (skeleton.joints.empty()) return InvalidArgument("clip has no joints");
  if (motion.channels != skeleton.channel_count) {
    return InvalidArgument("motion has " + std::to_string(motion.channels) +
                           " channels, the skeleton " + std::to_string(skeleton.channel_count));
  }
  const int joints = static_cast<int>(skeleton.joints.size());
  MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(in.signature, joints, motion.frames));
  PreparedClip p;
  p.in = &in;
  if (in.provenance) {
    for (const std::string& parent : in.provenance->parent_ids) {
      MOTIONDB_RETURN_IF_ERROR(ValidateClipId(parent));
      if (!p.parent_ids.empty()) p.parent_ids += ',';
      p.parent_ids += parent;
    }
  }
  Result<std::string> motion_blob = EncodeMotion(motion);
  if (!motion_blob.ok()) return motion_blob.status();
  p.motion_blob = std::move(motion_blob).value();
  p.id = ContentId(in.source);
  if (p.id.empty()) return Internal("SHA-256 failed");
  if (encode_source(p.id)) p.source = EncodeSource(in.source);
  p.hierarchy = EncodeHierarchy(skeleton);
  p.skeleton_id = ContentId(p.hierarchy);
  p.canonical = EncodeNameList(in.signature.mapping.canonical);
  p.sig = EncodeForStorage(in.signature);
  for (const Signature& extra : in.extra_signatures) {
    MOTIONDB_RETURN_IF_ERROR(ValidateSignatureFor(extra, joints, motion.frames));
    p.extras.push_back(EncodeForStorage(extra));
    for (std::size_t k = 0; k + 1 < p.extras.size(); ++k) {
      if (p.extras[k].settings == p.extras.back().settings) {
        return InvalidArgument("two extra signatures with settings " + p.extras.back().settings);
      }
    }
    if (p.extras.back().settings == p.sig.settings) {
      return InvalidArgument("an extra signature repeats the main signature's settings " +
                             p.sig.settings);
    }
  }
  return p;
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
