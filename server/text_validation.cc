#include "server/text_validation.h"

#include <cstdint>
#include <cstdio>

#include "server/status_mapping.h"
#include "storage/repository.h"

namespace motiondb::server {
namespace {

std::string CodePoint(std::uint32_t cp) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(cp));
  return buf;
}

// A short, printable excerpt of a value for a message (never the whole of a long value).
std::string Excerpt(std::string_view text) {
  std::string out;
  for (char c : text.substr(0, 40)) {
    const unsigned char u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f && c != '"') ? c : '?';
  }
  if (text.size() > 40) out += "...";
  return out;
}

grpc::Status Invalid(std::string message) {
  return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, std::move(message));
}

}  // namespace

std::string TextProblem(std::string_view text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const std::size_t at = i + 1;  // 1-based, for messages
    const unsigned char b = s[i];
    std::uint32_t cp = 0;
    std::size_t len = 0;
    std::uint32_t min = 0;
    if (b < 0x80) {
      cp = b;
      len = 1;
    } else if (b >= 0xC2 && b <= 0xDF) {
      cp = b & 0x1F;
      len = 2;
      min = 0x80;
    } else if (b >= 0xE0 && b <= 0xEF) {
      cp = b & 0x0F;
      len = 3;
      min = 0x800;
    } else if (b >= 0xF0 && b <= 0xF4) {
      cp = b & 0x07;
      len = 4;
      min = 0x10000;
    } else {
      return "invalid UTF-8 at byte " + std::to_string(at);
    }
    if (i + len > n) return "invalid UTF-8 at byte " + std::to_string(at) + " (truncated sequence)";
    for (std::size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return "invalid UTF-8 at byte " + std::to_string(at + k);
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      return "invalid UTF-8 at byte " + std::to_string(at) + " (overlong, surrogate or too large)";
    }
    if (cp < 0x20 || (cp >= 0x7F && cp <= 0x9F)) {
      return "control character " + CodePoint(cp) + " at byte " + std::to_string(at);
    }
    i += len;
  }
  return std::string();
}

grpc::Status ValidateClipName(std::string_view field, std::string_view name) {
  // The wording starts like storage's own check, so callers see one message for one rule.
  const std::string rule = std::string(field) + ": clip name must be 1-" +
                           std::to_string(kMaxClipNameBytes) +
                           " bytes without NUL or other control characters, in UTF-8";
  if (name.empty()) return Invalid(rule + "; it is empty");
  if (name.size() > kMaxClipNameBytes) {
    return Invalid(rule + "; it has " + std::to_string(name.size()) + " bytes");
  }
  if (std::string p = TextProblem(name); !p.empty()) return Invalid(rule + "; " + p);
  return grpc::Status::OK;
}

grpc::Status ValidateNamePrefix(std::string_view prefix) {
  if (prefix.size() > kMaxClipNameBytes) {
    return Invalid("name_prefix: must be at most " + std::to_string(kMaxClipNameBytes) +
                   " bytes; it has " + std::to_string(prefix.size()));
  }
  if (std::string p = TextProblem(prefix); !p.empty()) {
    return Invalid("name_prefix: must be UTF-8 without control characters; " + p);
  }
  return grpc::Status::OK;
}

grpc::Status ValidateTagValues(const google::protobuf::Map<std::string, std::string>& tags) {
  for (const auto& [key, value] : tags) {
    if (std::string p = TextProblem(value); !p.empty()) {
      return Invalid("tag \"" + Excerpt(key) +
                     "\": value must be UTF-8 without NUL or other control characters; " + p);
    }
  }
  return grpc::Status::OK;
}

grpc::Status ValidatePageToken(std::string_view token) {
  // Same wording as storage's HMAC check: to the caller, every bad token is one not issued.
  if (token.size() > kMaxPageTokenBytes) {
    return Invalid("page token was not issued by this server (" + std::to_string(token.size()) +
                   " bytes; issued tokens have at most " + std::to_string(kMaxPageTokenBytes) +
                   ")");
  }
  for (std::size_t i = 0; i < token.size(); ++i) {
    const char c = token[i];
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) {
      return Invalid("page token was not issued by this server for this query (byte " +
                     std::to_string(i + 1) + " is not a lowercase hex digit)");
    }
  }
  return grpc::Status::OK;
}

}  // namespace motiondb::server
