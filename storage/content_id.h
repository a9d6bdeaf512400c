// Content addressing: a clip's id is the lowercase hex SHA-256 of its exact bytes.
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace motiondb {

// 64 lowercase hex digits. Uses OpenSSL's EVP interface.
std::string ContentId(std::string_view bytes);

// ContentId of bytes that come in pieces (an upload's chunks, hashed as they arrive): Update
// with each piece in order, then Finish once.
class ContentHasher {
 public:
  ContentHasher();
  ~ContentHasher();
  ContentHasher(const ContentHasher&) = delete;
  ContentHasher& operator=(const ContentHasher&) = delete;

  void Update(std::string_view bytes);
  // ContentId of everything given to Update; "" if OpenSSL failed (as ContentId).
  std::string Finish();

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

// True for exactly 64 characters of [0-9a-f].
bool IsWellFormedId(std::string_view id);

}  // namespace motiondb
