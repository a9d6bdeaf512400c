// Content addressing: a clip's id is the lowercase hex SHA-256 of its exact bytes.
#pragma once

#include <string>
#include <string_view>

namespace motiondb {

// 64 lowercase hex digits. Uses OpenSSL's EVP interface.
std::string ContentId(std::string_view bytes);

// True for exactly 64 characters of [0-9a-f].
bool IsWellFormedId(std::string_view id);

}  // namespace motiondb
