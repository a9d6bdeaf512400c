// The motion the ranking features are computed from (motion_features.h
// kFeatureSmoothingSeconds: every channel replaced by its centred moving average over +-h
// frames, rotation channels unwrapped first, the window shrunk at the clip's ends), a range of
// frames at a time: a reader holds a few rows of it, never a whole smoothed copy of the clip
// (480 MB for a clip at the upload caps).
//
// Row f is the same whatever the range it is asked in and wherever the reader was before: the
// unwrapping counts whole turns exactly (below), and each smoothed value is its window's sum in
// frame order, divided by the window's length. SmoothForFeatures (motion_features.h) is these
// rows for the whole clip.
#pragma once

#include <optional>
#include <vector>

#include "engine/clip.h"
#include "engine/motion_rows.h"

namespace motiondb {

class SmoothedMotion {
 public:
  // h = floor(half_window_seconds / frame_time + 0.001); no smoothing when h < 1 or the clip
  // has fewer than 3 frames. Keeps a reference to `rows` (or `motion`), which must outlive it
  // and match the skeleton's channel layout.
  SmoothedMotion(const Skeleton& skeleton, const MotionRows& rows, double half_window_seconds);
  SmoothedMotion(const Skeleton& skeleton, const Motion& motion, double half_window_seconds);
  SmoothedMotion(const SmoothedMotion&) = delete;
  SmoothedMotion& operator=(const SmoothedMotion&) = delete;

  const MotionRows& input() const { return *rows_; }
  // False when the smoothed rows are the input's own (h < 1 or fewer than 3 frames): a reader
  // may then read the input directly.
  bool smooths() const { return h_ >= 1; }
  int half_window() const { return h_; }

  // Where a reader is: turns[k] is 360 x the whole turns WrapDegrees (rotation.h) takes off the
  // steps of rotation channel k from frame 0 up to `frame`. Whole multiples of 360 far below
  // 2^53 (numeric_limits.h caps the values), so moving a cursor either way is exact and the
  // count at a frame does not depend on the way there. One cursor per thread.
  struct Cursor {
    int frame = 0;
    std::vector<double> turns;
    std::vector<double> unwrapped;  // scratch of Rows: the unwrapped input rows it reads
    std::vector<double> input;      // scratch of the input rows read (MotionRows::Read)
    // PositionValue's window of input rows [block_first, block_first + block_count).
    const double* block = nullptr;
    int block_first = 0, block_count = 0;
    std::vector<double> block_rows;
  };
  // A cursor at frame 0 whose scratch already fits Rows of up to max_count frames (so Rows on
  // another thread does not allocate).
  Cursor Start(int max_count = 0) const;

  // The smoothed rows of frames [first, first + count) into out, row after row (count x
  // channels values), reading input rows [first - h, first + count + h) once. Moves the cursor
  // (to frame first + count - 1 + h, or the last frame).
  void Rows(int first, int count, Cursor& cursor, double* out) const;

  // The smoothed value of a channel that is not a rotation (nothing to unwrap) in one frame:
  // the bits Rows gives. Reads the input a window of rows at a time into the cursor (a scan
  // along the frames reads each row once), without moving its turns.
  double PositionValue(int frame, int channel, Cursor& cursor) const;

 private:
  void Init(const Skeleton& skeleton, double half_window_seconds);
  void MoveTo(Cursor& cursor, int frame) const;
  // Adds sign x the turns of the step from row `before` to row `row` to turns.
  void AddTurns(const double* row, const double* before, double sign, double* turns) const;

  std::optional<InMemoryRows> own_rows_;  // for the Motion constructor
  const MotionRows* rows_ = nullptr;
  std::vector<double> rotation_;  // per channel: 1 for a rotation channel, else 0
  int h_ = 0;
};

}  // namespace motiondb
