// A clip's motion rows read a range at a time, wherever they are: in the clip's values in
// memory (InMemoryRows), or in a file the parse wrote them to (MotionSpill), for a clip too
// large to hold whole. The analysis (engine/signature.h) reads its rows only through this, a
// block of frames at a time, so that its memory does not grow with the clip.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

class MotionRows {
 public:
  virtual ~MotionRows() = default;
  int frames() const { return frames_; }
  int channels() const { return channels_; }
  double frame_time() const { return frame_time_; }

  // Rows [first, first + count) (0 <= first, first + count <= frames()), count x channels()
  // values row after row: a pointer into memory that holds them already, or into `scratch`,
  // resized and filled. Valid until `scratch` or the rows change. Thread-safe.
  virtual const double* Read(int first, int count, std::vector<double>& scratch) const = 0;
  // Whether every Read so far got its rows: a failed read (an I/O error) gives zeros and is
  // reported here, so that a computation over the rows checks once, at its end.
  virtual Status status() const { return Status::Ok(); }
  // Where a computation over the rows may keep its own scratch files (frame_track.h), so that
  // its memory does not grow with the clip either; null: in memory.
  virtual const std::string* spill_dir() const { return nullptr; }

 protected:
  void SetShape(int frames, int channels, double frame_time) {
    frames_ = frames;
    channels_ = channels;
    frame_time_ = frame_time;
  }

 private:
  int frames_ = 0;
  int channels_ = 0;
  double frame_time_ = 0.0;
};

// The rows of a Motion in memory; keeps a reference to it (and to `spill_dir`, when given: a
// folder for the per-frame tracks of a long clip, frame_track.h).
class InMemoryRows final : public MotionRows {
 public:
  explicit InMemoryRows(const Motion& motion, const std::string* spill_dir = nullptr)
      : motion_(motion), spill_dir_(spill_dir) {
    SetShape(motion.frames, motion.channels, motion.frame_time);
  }
  const double* Read(int first, int /*count*/, std::vector<double>& /*scratch*/) const override {
    return motion_.values.data() + static_cast<std::size_t>(first) * motion_.channels;
  }
  const std::string* spill_dir() const override { return spill_dir_; }

 private:
  const Motion& motion_;
  const std::string* spill_dir_;
};

// Rows written by the parse of a large clip (bvh_reader.h) to a file of their own, 8 bytes a
// value, and read back a range at a time: the file has no name (it is unlinked at once) and
// goes when this does. Its pages live in the page cache, which the kernel writes out and drops
// under memory pressure, instead of in the daemon's memory.
class MotionSpill final : public MotionRows {
 public:
  // An empty spill in `dir` (a folder on disk, not a tmpfs). kResourceExhausted on a full disk,
  // kUnavailable on other I/O errors.
  static Result<std::unique_ptr<MotionSpill>> Create(const std::string& dir);
  ~MotionSpill() override;
  MotionSpill(const MotionSpill&) = delete;
  MotionSpill& operator=(const MotionSpill&) = delete;

  // While writing: appends values (whole rows, in frame order).
  Status Append(std::span<const double> values);
  // Drops every value appended (a parse that starts again).
  Status Reset();
  // Done writing: the rows' shape (frames x channels must be the values appended).
  Status Finish(int frames, int channels, double frame_time);

  const double* Read(int first, int count, std::vector<double>& scratch) const override;
  Status status() const override;
  const std::string* spill_dir() const override { return &dir_; }

 private:
  MotionSpill(int fd, std::string dir) : fd_(fd), dir_(std::move(dir)) {}

  int fd_ = -1;
  std::string dir_;          // for messages
  std::size_t written_ = 0;  // values
  mutable std::atomic<bool> failed_{false};
  mutable std::mutex error_mu_;
  mutable std::string error_;
};

}  // namespace motiondb
