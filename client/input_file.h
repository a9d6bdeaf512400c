// Reading a file the user named on the command line: the whole file, or the operating system's
// reason it cannot be read ("walk.bvh: No such file or directory").
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace motiondb::cli {

// Reads `path` whole into *bytes. On failure returns false and sets *error to
// "PATH: <strerror>" (a folder: "PATH: Is a directory").
bool ReadInputFile(const std::string& path, std::string* bytes, std::string* error);

// A buffer that files are read into one after another, as `motiondb upload` sends a folder:
// it grows to the largest file so far and is never zeroed, so after the first files reading one
// costs the read alone. A fresh buffer of a large clip's size cost a zeroing pass and a page
// fault every 4 KB: 5-10 % of the client's CPU on a folder of large clips (BENCHMARKS.md).
class InputBuffer {
 public:
  // Reads `path` whole; *bytes views this buffer until the next Read. On failure returns false
  // and sets *error as ReadInputFile does.
  bool Read(const std::string& path, std::string_view* bytes, std::string* error);

 private:
  // To at least `at_least` bytes, its first `keep` bytes kept.
  void Grow(std::size_t at_least, std::size_t keep);

  std::unique_ptr<char[]> data_;
  std::size_t capacity_ = 0;
};

// Whether `path` can be opened for reading; on false *error is as ReadInputFile's.
bool CanReadInputFile(const std::string& path, std::string* error);

}  // namespace motiondb::cli
