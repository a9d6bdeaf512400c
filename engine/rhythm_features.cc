#include "engine/rhythm_features.h"

#include <algorithm>
#include <cmath>

namespace motiondb {

StrokeSampler::StrokeSampler(std::size_t points, double frame_time)
    : points_(points),
      last_(points > 0 ? static_cast<double>(points - 1) : 0.0),
      // The path at times 0, kStrokeSampleSeconds, 2 kStrokeSampleSeconds, ... (linear between
      // frames; every frame when frame_time is not positive).
      step_(frame_time > 0 ? kStrokeSampleSeconds / frame_time : 1.0),
      next_(step_) {}

void StrokeSampler::Sample(const Vec3& p) {
  for (int k = 0; k < 3; ++k) {
    length_[k] += std::abs(p[k] - previous_[k]);
    lo_[k] = std::min(lo_[k], p[k]);
    hi_[k] = std::max(hi_[k], p[k]);
  }
  previous_ = p;
}

void StrokeSampler::Add(const Vec3& p) {
  before_ = latest_;
  latest_ = p;
  ++added_;
  if (added_ == 1) {
    previous_ = lo_ = hi_ = p;
    return;
  }
  if (points_ < 2) return;
  // Samples between points added_ - 2 and added_ - 1: those whose segment i (clamped to the
  // last one) is added_ - 2.
  const std::size_t segment = added_ - 2;
  while (next_ <= last_ + 1e-9) {
    const double f = std::min(next_, last_);
    const std::size_t i = std::min(static_cast<std::size_t>(f), points_ - 2);
    if (i != segment) break;
    const double w = f - static_cast<double>(i);
    Vec3 q;
    for (int k = 0; k < 3; ++k) q[k] = before_[k] + w * (latest_[k] - before_[k]);
    Sample(q);
    next_ += step_;
  }
}

double StrokeSampler::Measure() const {
  if (points_ < 2 || added_ < points_) return 0;
  double strokes = 0.5, largest = 0;
  for (int k = 0; k < 3; ++k) {
    const double range = hi_[k] - lo_[k];
    largest = std::max(largest, range);
    if (k < 2) strokes = std::max(strokes, length_[k] / (2 * std::max(range, kStrokeRange)));
  }
  return std::min(1.0, largest / kActiveRange) * std::log(strokes);
}

double StrokeMeasure(std::span<const Vec3> path, double frame_time) {
  StrokeSampler sampler(path.size(), frame_time);
  for (const Vec3& p : path) sampler.Add(p);
  return sampler.Measure();
}

}  // namespace motiondb
