#include "engine/smoothed_motion.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "engine/rotation.h"
#include "engine/smoothing_simd.h"

namespace motiondb {
namespace {

// Input rows are read this many at a time when a cursor moves far or PositionValue scans.
constexpr int kReadRows = 256;

}  // namespace

SmoothedMotion::SmoothedMotion(const Skeleton& skeleton, const MotionRows& rows,
                               double half_window_seconds)
    : rows_(&rows) {
  Init(skeleton, half_window_seconds);
}

SmoothedMotion::SmoothedMotion(const Skeleton& skeleton, const Motion& motion,
                               double half_window_seconds)
    : own_rows_(std::in_place, motion), rows_(&*own_rows_) {
  Init(skeleton, half_window_seconds);
}

void SmoothedMotion::Init(const Skeleton& skeleton, double half_window_seconds) {
  const MotionRows& rows = *rows_;
  rotation_.assign(static_cast<std::size_t>(rows.channels()), 0.0);
  const int h =
      rows.frame_time() > 0 ? static_cast<int>(half_window_seconds / rows.frame_time() + 1e-3) : 0;
  h_ = h >= 1 && rows.frames() >= 3 ? h : 0;
  for (const Joint& j : skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      rotation_[j.first_channel + k] = IsRotation(j.channels[k]) ? 1.0 : 0.0;
    }
  }
}

SmoothedMotion::Cursor SmoothedMotion::Start(int max_count) const {
  Cursor c;
  c.turns.assign(rotation_.size(), 0.0);
  if (smooths() && max_count > 0) {
    c.unwrapped.resize(static_cast<std::size_t>(max_count + 2 * h_) * rotation_.size());
    c.input.resize(c.unwrapped.size());
  }
  return c;
}

// Exact: whole multiples of 360 far below 2^53.
void SmoothedMotion::AddTurns(const double* row, const double* before, double sign,
                              double* turns) const {
  // Most rows wrap nowhere: a check that runs in vector lanes first.
  bool wraps = false;
  for (std::size_t k = 0; k < rotation_.size(); ++k) {
    const double step = row[k] - before[k];
    wraps |= (rotation_[k] != 0) & ((step <= -180.0) | (step > 180.0));
  }
  if (!wraps) return;
  for (std::size_t k = 0; k < rotation_.size(); ++k) {
    const double step = row[k] - before[k];
    if (rotation_[k] && !(step > -180.0 && step <= 180.0)) {
      turns[k] += sign * 360.0 * std::round((WrapDegrees(step) - step) / 360.0);
    }
  }
}

void SmoothedMotion::MoveTo(Cursor& cursor, int frame) const {
  const std::size_t channels = rotation_.size();
  // The steps between the two frames, kReadRows rows (and the one before them) at a time.
  while (cursor.frame != frame) {
    const bool up = cursor.frame < frame;
    const int lo = up ? cursor.frame : std::max(frame, cursor.frame - kReadRows);
    const int hi = up ? std::min(frame, cursor.frame + kReadRows) : cursor.frame;
    const double* rows = rows_->Read(lo, hi - lo + 1, cursor.input);
    if (up) {
      for (int f = lo + 1; f <= hi; ++f) {
        AddTurns(rows + (f - lo) * channels, rows + (f - 1 - lo) * channels, 1.0,
                 cursor.turns.data());
      }
    } else {
      for (int f = hi; f > lo; --f) {
        AddTurns(rows + (f - lo) * channels, rows + (f - 1 - lo) * channels, -1.0,
                 cursor.turns.data());
      }
    }
    cursor.frame = up ? hi : lo;
  }
}

void SmoothedMotion::Rows(int first, int count, Cursor& cursor, double* out) const {
  if (count <= 0) return;
  const std::size_t channels = rotation_.size();
  if (!smooths()) {
    const double* rows = rows_->Read(first, count, cursor.input);
    if (rows != out) std::copy_n(rows, static_cast<std::size_t>(count) * channels, out);
    return;
  }
  const int frames = rows_->frames();
  const int lo = std::max(0, first - h_);
  const int hi = std::min(first + count - 1 + h_, frames - 1);
  const std::size_t needed = static_cast<std::size_t>(hi - lo + 1) * channels;
  if (cursor.unwrapped.size() < needed) cursor.unwrapped.resize(needed);
  // A rotation channel is unwrapped (averaging across a +-180 jump would be garbage) as its
  // value plus its turns up to that frame.
  MoveTo(cursor, lo);
  const double* input = rows_->Read(lo, hi - lo + 1, cursor.input);
  double* turns = cursor.turns.data();
  const std::size_t n = static_cast<std::size_t>(hi - lo + 1);
  // In SIMD lanes up to each row where a channel wraps, whose turns change here first.
  for (std::size_t r = 0;; ++r) {
    r = simd::AddTurnsUntilWrap(input, n, channels, rotation_.data(), turns, r,
                                cursor.unwrapped.data());
    if (r == n) break;
    const double* row = input + r * channels;
    AddTurns(row, row - channels, 1.0, turns);
    double* dst = cursor.unwrapped.data() + r * channels;
    for (std::size_t k = 0; k < channels; ++k) dst[k] = row[k] + turns[k];
  }
  cursor.frame = hi;
  for (int f = first; f < first + count; ++f) {
    // The window shrinks symmetrically at the ends so the first and last frames stay put.
    const int r = std::min({h_, f, frames - 1 - f});
    const double* begin = cursor.unwrapped.data() + static_cast<std::size_t>(f - r - lo) * channels;
    simd::WindowMean(begin, channels, 2 * r + 1,
                     out + static_cast<std::size_t>(f - first) * channels);
  }
}

double SmoothedMotion::PositionValue(int frame, int channel, Cursor& cursor) const {
  const int frames = rows_->frames();
  const int r = smooths() ? std::min({h_, frame, frames - 1 - frame}) : 0;
  const int lo = frame - r, hi = frame + r;
  if (cursor.block == nullptr || lo < cursor.block_first ||
      hi >= cursor.block_first + cursor.block_count) {
    // A window from lo on, so that a scan up the frames reads each row once.
    cursor.block_first = lo;
    cursor.block_count = std::min(frames - lo, std::max(hi - lo + 1, kReadRows));
    cursor.block = rows_->Read(cursor.block_first, cursor.block_count, cursor.block_rows);
  }
  const std::size_t channels = rotation_.size();
  auto at = [&](int f) {
    return cursor.block[static_cast<std::size_t>(f - cursor.block_first) * channels + channel];
  };
  if (!smooths()) return at(frame);
  // As Rows: each value plus its turns, which are +0.0 for a channel that is no rotation (and
  // turn a -0.0 into +0.0).
  double sum = at(lo) + 0.0;
  for (int i = lo + 1; i <= hi; ++i) sum += at(i) + 0.0;
  const double n = 2 * r + 1;
  return sum / n;
}

}  // namespace motiondb
