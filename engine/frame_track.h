// A per-frame track of numbers the feature pass keeps (each foot's height and speed, the root's
// speed) and reads again once the clip's end is known. In memory; or, for a clip whose rows are
// spilled to a file (MotionRows::spill_dir: a clip too large to hold), in memory up to kBlock
// values and in a nameless file of its own beyond them, so that it does not grow with the clip.
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "engine/status.h"

namespace motiondb {

class FrameTrack {
 public:
  static constexpr std::size_t kBlock = std::size_t{1} << 16;  // values

  // spill_dir null or empty: always in memory.
  explicit FrameTrack(const std::string* spill_dir = nullptr);
  ~FrameTrack();
  FrameTrack(FrameTrack&& other) noexcept;
  FrameTrack& operator=(FrameTrack&&) = delete;
  FrameTrack(const FrameTrack&) = delete;
  FrameTrack& operator=(const FrameTrack&) = delete;

  void Add(double v) {
    held_.push_back(v);
    ++size_;
    if (held_.size() >= kBlock && spill_dir_ != nullptr) Spill();
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // Every value, when none went to the file (else empty).
  std::span<const double> all() const {
    return written_ == 0 ? std::span<const double>(held_) : std::span<const double>();
  }

  // Calls f(const double* values, std::size_t first, std::size_t count) for consecutive pieces
  // of [begin, end): in order, or from the last piece to the first.
  template <typename F>
  void ForEachPiece(std::size_t begin, std::size_t end, F&& f) const {
    std::vector<double> scratch;
    for (std::size_t at = begin; at < end;) {
      const std::size_t n = PieceAt(at, end, scratch);
      f(Piece(at, scratch), at, n);
      at += n;
    }
  }
  template <typename F>
  void ForEachPieceBackward(std::size_t begin, std::size_t end, F&& f) const {
    std::vector<double> scratch;
    for (std::size_t stop = end; stop > begin;) {
      // The piece that ends at `stop`: from the block (or the held part) it is in.
      const std::size_t start = stop > written_ ? std::max(begin, written_)
                                                : std::max(begin, (stop - 1) / kBlock * kBlock);
      PieceAt(start, stop, scratch);
      f(Piece(start, scratch), start, stop - start);
      stop = start;
    }
  }

  // The values from `begin` on, one at a time, a piece read at a time.
  class Reader {
   public:
    explicit Reader(const FrameTrack& track, std::size_t begin = 0) : track_(track), at_(begin) {}
    double Next() {
      if (left_ == 0) {
        left_ = track_.PieceAt(at_, track_.size(), scratch_);
        piece_ = track_.Piece(at_, scratch_);
        at_ += left_;
      }
      --left_;
      return *piece_++;
    }

   private:
    const FrameTrack& track_;
    std::size_t at_;
    std::size_t left_ = 0;
    const double* piece_ = nullptr;
    std::vector<double> scratch_;
  };

  // Whether every read of the file succeeded (a failed read gives zeros). A failed write keeps
  // the values in memory instead.
  Status status() const;

 private:
  void Spill();
  // Reads [at, min(end, the end of at's block or the file)) into scratch if it is in the file;
  // returns its length.
  std::size_t PieceAt(std::size_t at, std::size_t end, std::vector<double>& scratch) const;
  const double* Piece(std::size_t at, const std::vector<double>& scratch) const {
    return at >= written_ ? held_.data() + (at - written_) : scratch.data();
  }

  const std::string* spill_dir_ = nullptr;
  int fd_ = -1;
  std::size_t size_ = 0;
  std::size_t written_ = 0;  // values in the file: [0, written_); held_ is [written_, size_)
  std::vector<double> held_;
  mutable std::string error_;
};

// The k-th smallest (0-based) of a's and b's values together: std::nth_element's for tracks in
// memory; for spilled ones, a selection over the values' order-preserving bit patterns, 16 bits
// a pass, reading the tracks a piece at a time (the same value).
double NthSmallest(const FrameTrack& a, const FrameTrack& b, std::size_t k);

}  // namespace motiondb
