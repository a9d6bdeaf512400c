// A file mapped read-only into memory, for parsing a large clip without reading it into a
// buffer of its own: the text stays in the page cache, and the parser gives back the pages it
// has read (Release) so that they leave the process's resident memory as it goes.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "engine/status.h"

namespace motiondb {

class MappedFile {
 public:
  MappedFile() = default;
  // Maps the first `size` bytes of the open file `fd` (which may be closed afterwards); `name`
  // is for messages. An empty file maps nothing (bytes() is empty).
  static Result<MappedFile> Map(int fd, std::size_t size, const std::string& name);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile();

  std::string_view bytes() const { return {data_, size_}; }
  // Drops the whole pages inside [begin, end) (pointers into bytes()) from the process's
  // memory. The bytes stay readable: a page read again comes back from the page cache.
  void Release(const char* begin, const char* end) const;

 private:
  char* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace motiondb
