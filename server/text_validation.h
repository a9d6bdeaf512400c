// Checks of the free text a request carries (clip names, name prefixes, tag values, page
// tokens) before it reaches storage or the log: length caps, valid UTF-8, no control
// characters. Each returns INVALID_ARGUMENT naming the field and the first bad byte
// (README "Security"). Storage applies its own caps as well (storage/repository.h).
#pragma once

#include <google/protobuf/map.h>
#include <grpcpp/support/status.h>

#include <string>
#include <string_view>

namespace motiondb::server {

// The longest page token the server issues is about 2.3 KB (hex of the last name, id, filter
// fingerprint and MAC); anything longer was not issued.
inline constexpr std::size_t kMaxPageTokenBytes = 4096;

// "" when text is valid UTF-8 (shortest form, no surrogates, <= U+10FFFF) with no control
// character (U+0000-U+001F, U+007F-U+009F); else the first problem, e.g.
// "invalid UTF-8 at byte 4" or "control character U+000A at byte 7" (bytes count from 1).
std::string TextProblem(std::string_view text);

// A clip name (UploadHeader.name, BlendRequest.store_name): 1..1024 bytes, TextProblem-clean.
grpc::Status ValidateClipName(std::string_view field, std::string_view name);
// ListClipsRequest.name_prefix: 0..1024 bytes, TextProblem-clean.
grpc::Status ValidateNamePrefix(std::string_view prefix);
// Tag values: TextProblem-clean (keys and the size caps are checked by storage).
grpc::Status ValidateTagValues(const google::protobuf::Map<std::string, std::string>& tags);
// A page token: empty, or 1..kMaxPageTokenBytes lowercase hex digits (what the server issues);
// the HMAC check stays in storage.
grpc::Status ValidatePageToken(std::string_view token);

}  // namespace motiondb::server
