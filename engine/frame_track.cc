#include "engine/frame_track.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

#include "engine/file_io.h"

namespace motiondb {

FrameTrack::FrameTrack(const std::string* spill_dir)
    : spill_dir_(spill_dir != nullptr && !spill_dir->empty() ? spill_dir : nullptr) {}

FrameTrack::~FrameTrack() {
  if (fd_ >= 0) ::close(fd_);
}

FrameTrack::FrameTrack(FrameTrack&& other) noexcept
    : spill_dir_(other.spill_dir_),
      fd_(std::exchange(other.fd_, -1)),
      size_(std::exchange(other.size_, 0)),
      written_(std::exchange(other.written_, 0)),
      held_(std::move(other.held_)),
      error_(std::move(other.error_)) {}

void FrameTrack::Spill() {
  // On failure the values stay in memory (and the rest of the track with them): the answer is
  // the same, only the memory grows. Not an error of the track.
  if (fd_ < 0) {
    Result<NewFile> file = CreateFile(*spill_dir_, "track-", "", /*nameless=*/true);
    if (!file.ok()) {
      spill_dir_ = nullptr;
      return;
    }
    fd_ = file->fd;
  }
  // Blocks are appended in order: the file's position is written_.
  if (!WriteAll(fd_, held_.data(), held_.size() * sizeof(double), "a frame track").ok()) {
    spill_dir_ = nullptr;
    return;
  }
  written_ += held_.size();
  held_.clear();
}

std::size_t FrameTrack::PieceAt(std::size_t at, std::size_t end,
                                std::vector<double>& scratch) const {
  if (at >= written_) return end - at;
  const std::size_t stop = std::min({end, (at / kBlock + 1) * kBlock, written_});
  const std::size_t n = stop - at;
  scratch.resize(n);
  char* p = reinterpret_cast<char*>(scratch.data());
  std::size_t left = n * sizeof(double);
  auto offset = static_cast<off_t>(at * sizeof(double));
  while (left > 0) {
    const ssize_t got = ::pread(fd_, p, left, offset);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      if (error_.empty()) {
        error_ = std::string("cannot read a frame track: ") + std::strerror(errno);
      }
      std::fill(scratch.begin(), scratch.end(), 0.0);
      break;
    }
    p += got;
    offset += got;
    left -= static_cast<std::size_t>(got);
  }
  return n;
}

Status FrameTrack::status() const { return error_.empty() ? Status::Ok() : Unavailable(error_); }

namespace {

// Ordered as the doubles are (for finite values; -0.0 just below +0.0).
std::uint64_t OrderKey(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return (u >> 63) != 0 ? ~u : u | (std::uint64_t{1} << 63);
}

double FromOrderKey(std::uint64_t key) {
  const std::uint64_t u = (key >> 63) != 0 ? key & ~(std::uint64_t{1} << 63) : ~key;
  double v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

}  // namespace

double NthSmallest(const FrameTrack& a, const FrameTrack& b, std::size_t k) {
  if (a.size() + b.size() == 0) return 0;
  k = std::min(k, a.size() + b.size() - 1);
  if (a.all().size() == a.size() && b.all().size() == b.size()) {  // both in memory
    std::vector<double> all(a.all().begin(), a.all().end());
    all.insert(all.end(), b.all().begin(), b.all().end());
    std::nth_element(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(k), all.end());
    return all[k];
  }
  // Four passes: each fixes 16 more bits of the k-th key, counting the keys that share the bits
  // fixed so far.
  std::uint64_t prefix = 0, mask = 0;
  std::vector<std::uint32_t> counts(std::size_t{1} << 16);
  for (int shift = 48; shift >= 0; shift -= 16) {
    std::fill(counts.begin(), counts.end(), 0);
    for (const FrameTrack* t : {&a, &b}) {
      t->ForEachPiece(0, t->size(), [&](const double* v, std::size_t, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) {
          const std::uint64_t key = OrderKey(v[i]);
          if ((key & mask) == prefix) ++counts[(key >> shift) & 0xFFFF];
        }
      });
    }
    std::size_t bucket = 0;
    while (bucket + 1 < counts.size() && k >= counts[bucket]) k -= counts[bucket++];
    prefix |= static_cast<std::uint64_t>(bucket) << shift;
    mask |= std::uint64_t{0xFFFF} << shift;
  }
  return FromOrderKey(prefix);
}

}  // namespace motiondb
