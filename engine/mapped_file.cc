#include "engine/mapped_file.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

namespace motiondb {

Result<MappedFile> MappedFile::Map(int fd, std::size_t size, const std::string& name) {
  MappedFile f;
  if (size == 0) return f;
  void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  if (p == MAP_FAILED) {
    const int err = errno;
    if (err == ENOMEM) return ResourceExhausted("cannot map " + name + ": " + std::strerror(err));
    return Unavailable("cannot map " + name + ": " + std::strerror(err));
  }
  // Read once from start to end: read-ahead helps, and pages behind are not needed again.
  ::madvise(p, size, MADV_SEQUENTIAL);
  f.data_ = static_cast<char*>(p);
  f.size_ = size;
  return f;
}

MappedFile::MappedFile(MappedFile&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
  if (this != &other) {
    if (data_ != nullptr) ::munmap(data_, size_);
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(data_, size_);
}

void MappedFile::Release(const char* begin, const char* end) const {
  static const auto kPage = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto lo = (reinterpret_cast<std::uintptr_t>(begin) + kPage - 1) & ~(kPage - 1);
  const auto hi = reinterpret_cast<std::uintptr_t>(end) & ~(kPage - 1);
  const auto first = reinterpret_cast<std::uintptr_t>(data_);
  if (data_ == nullptr || hi <= lo || lo < first || hi > first + size_) return;
  // A private mapping the process never wrote to: dropping its pages loses nothing.
  ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
}

}  // namespace motiondb
