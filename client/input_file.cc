#include "client/input_file.h"

#include <sys/stat.h>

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
  FilePtr f = Open(path, error);
  if (!f) return false;
  bytes->clear();
  // A regular file in one read straight into a buffer of its size (growing the string 64 KB at
  // a time copied a large clip twice over); then whatever more there is (a pipe, a growing file).
  struct stat st {};
  if (::fstat(::fileno(f.get()), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    bytes->resize(static_cast<std::size_t>(st.st_size));
    bytes->resize(std::fread(bytes->data(), 1, bytes->size(), f.get()));
  }
  char buffer[1 << 16];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f.get())) > 0) bytes->append(buffer, n);
  if (std::ferror(f.get())) {
    *error = path + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

bool CanReadInputFile(const std::string& path, std::string* error) {
  return Open(path, error) != nullptr;
}

}  // namespace motiondb::cli
