// Reads many small pieces of one file at once. An exact re-rank reads 30 feature rows of
// 1,664 bytes at random places (feature_file.h): one pread each is 30 system calls, about a
// quarter of an indexed FindSimilar's time on a virtual machine. With io_uring (liburing)
// they go in one submission, and the kernel serves pieces in the page cache inline. Where
// io_uring is not available (an old kernel, a seccomp profile that refuses it, as container
// runtimes' defaults often do) every piece is a pread, as before.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace motiondb::search {

// Reads `bytes` at `at` whole (retrying short reads); false on an error or the end of the file.
bool PreadAll(int fd, void* out, std::size_t bytes, off_t at);

struct ReadPiece {
  off_t offset = 0;
  std::size_t bytes = 0;
  void* out = nullptr;
};

// Thread-safe: each call borrows a ring of its own from a small pool.
class BatchReader {
 public:
  BatchReader();
  ~BatchReader();
  BatchReader(const BatchReader&) = delete;
  BatchReader& operator=(const BatchReader&) = delete;

  // Reads every piece whole from `fd`; false when one cannot be read (an I/O error, or past
  // the end of the file).
  bool Read(int fd, std::span<const ReadPiece> pieces);
  // False once io_uring could not be set up here (every Read is pread from then on).
  bool uses_io_uring() const { return !unavailable_.load(); }

 private:
  struct Ring;
  std::unique_ptr<Ring> Borrow();
  void Return(std::unique_ptr<Ring> ring);

  std::mutex mu_;
  std::vector<std::unique_ptr<Ring>> idle_;  // GUARDED_BY(mu_)
  std::atomic<bool> unavailable_{false};     // io_uring_queue_init failed once: pread only
};

}  // namespace motiondb::search
