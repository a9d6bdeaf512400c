#include "search/batch_reader.h"

#include <liburing.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace motiondb::search {

namespace {

constexpr unsigned kRingDepth = 64;     // pieces per submission
constexpr std::size_t kIdleRings = 16;  // rings kept for reuse (about one per busy thread)

bool PreadEach(int fd, std::span<const ReadPiece> pieces) {
  for (const ReadPiece& p : pieces) {
    if (!PreadAll(fd, p.out, p.bytes, p.offset)) return false;
  }
  return true;
}

}  // namespace

bool PreadAll(int fd, void* out, std::size_t bytes, off_t at) {
  auto* p = static_cast<char*>(out);
  while (bytes > 0) {
    const ssize_t n = ::pread(fd, p, bytes, at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    bytes -= static_cast<std::size_t>(n);
    at += n;
  }
  return true;
}

struct BatchReader::Ring {
  io_uring ring{};
  bool ok = false;
  Ring() { ok = io_uring_queue_init(kRingDepth, &ring, 0) == 0; }
  ~Ring() {
    if (ok) io_uring_queue_exit(&ring);
  }
  Ring(const Ring&) = delete;
  Ring& operator=(const Ring&) = delete;
};

BatchReader::BatchReader() = default;
BatchReader::~BatchReader() = default;

std::unique_ptr<BatchReader::Ring> BatchReader::Borrow() {
  {
    std::lock_guard lock(mu_);
    if (!idle_.empty()) {
      std::unique_ptr<Ring> r = std::move(idle_.back());
      idle_.pop_back();
      return r;
    }
  }
  auto r = std::make_unique<Ring>();
  if (!r->ok) {
    unavailable_ = true;
    return nullptr;
  }
  return r;
}

void BatchReader::Return(std::unique_ptr<Ring> ring) {
  std::lock_guard lock(mu_);
  if (idle_.size() < kIdleRings) idle_.push_back(std::move(ring));
}

bool BatchReader::Read(int fd, std::span<const ReadPiece> pieces) {
  if (pieces.size() < 2 || unavailable_) return PreadEach(fd, pieces);
  std::unique_ptr<Ring> r = Borrow();
  if (!r) return PreadEach(fd, pieces);
  bool ok = true;
  for (std::size_t first = 0; first < pieces.size(); first += kRingDepth) {
    const std::span<const ReadPiece> chunk =
        pieces.subspan(first, std::min<std::size_t>(kRingDepth, pieces.size() - first));
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      io_uring_sqe* sqe = io_uring_get_sqe(&r->ring);  // never null: the ring holds a chunk
      io_uring_prep_read(sqe, fd, chunk[i].out, static_cast<unsigned>(chunk[i].bytes),
                         static_cast<__u64>(chunk[i].offset));
      io_uring_sqe_set_data64(sqe, i);
    }
    const int submitted = io_uring_submit_and_wait(&r->ring, static_cast<unsigned>(chunk.size()));
    // Whatever went wrong with a piece (a short read, an error, a submission that failed) is
    // read again by pread, whole.
    std::vector<bool> done(chunk.size(), false);
    for (int reaped = 0; reaped < std::max(submitted, 0); ++reaped) {
      io_uring_cqe* cqe = nullptr;
      if (io_uring_wait_cqe(&r->ring, &cqe) != 0) break;
      const std::size_t i = static_cast<std::size_t>(io_uring_cqe_get_data64(cqe));
      if (i < chunk.size() && cqe->res == static_cast<int>(chunk[i].bytes)) done[i] = true;
      io_uring_cqe_seen(&r->ring, cqe);
    }
    if (submitted != static_cast<int>(chunk.size())) {
      // Unsubmitted entries would be sent with the next chunk: start from a fresh ring.
      r = std::make_unique<Ring>();
      if (!r->ok) {
        unavailable_ = true;
        r.reset();
      }
    }
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      if (!done[i] && !PreadAll(fd, chunk[i].out, chunk[i].bytes, chunk[i].offset)) ok = false;
    }
    if (!r) return ok && PreadEach(fd, pieces.subspan(first + chunk.size()));
  }
  Return(std::move(r));
  return ok;
}

}  // namespace motiondb::search
