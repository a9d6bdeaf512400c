#include "client/input_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace motiondb::cli {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// fopen succeeds on a folder under Linux; reading it then fails with EISDIR. Say so up front.
FilePtr Open(const std::string& path, std::string* error) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    *error = path + ": " + std::strerror(EISDIR);
    return nullptr;
  }
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) *error = path + ": " + std::strerror(errno);
  return f;
}

}  // namespace

bool ReadInputFile(const std::string& path, std::string* bytes, std::string* error) {
  InputBuffer buffer;
  std::string_view read;
  if (!buffer.Read(path, &read, error)) return false;
  bytes->assign(read);
  return true;
}

bool InputBuffer::Read(const std::string& path, std::string_view* bytes, std::string* error) {
  FilePtr f = Open(path, error);
  if (!f) return false;
  // A regular file is read in one go at its size; whatever more there is (a pipe, a growing
  // file) after it, the buffer doubling as needed.
  struct stat st {};
  if (::fstat(::fileno(f.get()), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    Grow(static_cast<std::size_t>(st.st_size) + 1, 0);  // + 1: room to see the end at once
  }
  std::size_t size = 0;
  for (;;) {
    if (size == capacity_) Grow(capacity_ * 2 + 1, size);
    const std::size_t n = std::fread(data_.get() + size, 1, capacity_ - size, f.get());
    size += n;
    if (n == 0) break;
  }
  if (std::ferror(f.get())) {
    *error = path + ": " + std::strerror(errno);
    return false;
  }
  *bytes = std::string_view(data_.get(), size);
  return true;
}

void InputBuffer::Grow(std::size_t at_least, std::size_t keep) {
  if (capacity_ >= at_least) return;
  const std::size_t capacity = std::max<std::size_t>(at_least, std::size_t{64} << 10);
  auto data = std::make_unique_for_overwrite<char[]>(capacity);
  if (keep > 0) std::memcpy(data.get(), data_.get(), keep);
  data_ = std::move(data);
  capacity_ = capacity;
}

bool CanReadInputFile(const std::string& path, std::string* error) {
  return Open(path, error) != nullptr;
}

}  // namespace motiondb::cli
