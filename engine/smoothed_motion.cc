#include "engine/smoothed_motion.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "engine/rotation.h"

namespace motiondb {

SmoothedMotion::SmoothedMotion(const Skeleton& skeleton, const Motion& motion,
                               double half_window_seconds)
    : motion_(motion), rotation_(static_cast<std::size_t>(motion.channels), 0) {
  const int h =
      motion.frame_time > 0 ? static_cast<int>(half_window_seconds / motion.frame_time + 1e-3) : 0;
  h_ = h >= 1 && motion.frames >= 3 ? h : 0;
  for (const Joint& j : skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      rotation_[j.first_channel + k] = IsRotation(j.channels[k]);
    }
  }
}

SmoothedMotion::Cursor SmoothedMotion::Start(int max_count) const {
  Cursor c;
  c.turns.assign(rotation_.size(), 0.0);
  if (smooths() && max_count > 0) {
    c.unwrapped.resize(static_cast<std::size_t>(max_count + 2 * h_) * rotation_.size());
  }
  return c;
}

// Exact: whole multiples of 360 far below 2^53.
void SmoothedMotion::AddTurns(int f, double sign, double* turns) const {
  const double* row = motion_.frame(f).data();
  const double* before = motion_.frame(f - 1).data();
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
  while (cursor.frame < frame) AddTurns(++cursor.frame, 1.0, cursor.turns.data());
  while (cursor.frame > frame) AddTurns(cursor.frame--, -1.0, cursor.turns.data());
}

void SmoothedMotion::Rows(int first, int count, Cursor& cursor, double* out) const {
  if (count <= 0) return;
  const std::size_t channels = rotation_.size();
  if (!smooths()) {
    std::copy_n(motion_.frame(first).data(), static_cast<std::size_t>(count) * channels, out);
    return;
  }
  const int frames = motion_.frames;
  const int lo = std::max(0, first - h_);
  const int hi = std::min(first + count - 1 + h_, frames - 1);
  const std::size_t needed = static_cast<std::size_t>(hi - lo + 1) * channels;
  if (cursor.unwrapped.size() < needed) cursor.unwrapped.resize(needed);
  // A rotation channel is unwrapped (averaging across a +-180 jump would be garbage) as its
  // value plus its turns up to that frame.
  MoveTo(cursor, lo);
  double* turns = cursor.turns.data();
  for (int f = lo; f <= hi; ++f) {
    if (f > lo) AddTurns(++cursor.frame, 1.0, turns);
    const double* row = motion_.frame(f).data();
    double* dst = cursor.unwrapped.data() + static_cast<std::size_t>(f - lo) * channels;
    for (std::size_t k = 0; k < channels; ++k) dst[k] = row[k] + turns[k];
  }
  for (int f = first; f < first + count; ++f) {
    // The window shrinks symmetrically at the ends so the first and last frames stay put.
    const int r = std::min({h_, f, frames - 1 - f});
    double* __restrict dst = out + static_cast<std::size_t>(f - first) * channels;
    const double* begin = cursor.unwrapped.data() + static_cast<std::size_t>(f - r - lo) * channels;
    std::copy_n(begin, channels, dst);
    for (int i = 1; i <= 2 * r; ++i) {
      const double* __restrict u = begin + static_cast<std::size_t>(i) * channels;
      for (std::size_t k = 0; k < channels; ++k) dst[k] += u[k];
    }
    const double n = 2 * r + 1;
    for (std::size_t k = 0; k < channels; ++k) dst[k] /= n;
  }
}

double SmoothedMotion::PositionValue(int frame, int channel) const {
  if (!smooths()) return motion_.at(frame, channel);
  const int r = std::min({h_, frame, motion_.frames - 1 - frame});
  // As Rows: each value plus its turns, which are +0.0 for a channel that is no rotation (and
  // turn a -0.0 into +0.0).
  double sum = motion_.at(frame - r, channel) + 0.0;
  for (int i = frame - r + 1; i <= frame + r; ++i) sum += motion_.at(i, channel) + 0.0;
  const double n = 2 * r + 1;
  return sum / n;
}

}  // namespace motiondb
