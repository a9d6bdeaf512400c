#include "engine/rhythm_features.h"

#include <algorithm>
#include <cmath>

namespace motiondb {

double StrokeMeasure(std::span<const Vec3> path, double frame_time) {
  if (path.size() < 2) return 0;
  // The path at times 0, kStrokeSampleSeconds, 2 kStrokeSampleSeconds, ... (linear between
  // frames; every frame when frame_time is not positive).
  const double last = static_cast<double>(path.size() - 1);
  const double step = frame_time > 0 ? kStrokeSampleSeconds / frame_time : 1.0;
  auto at = [&](double f) {
    const std::size_t i = std::min(static_cast<std::size_t>(f), path.size() - 2);
    const double w = f - static_cast<double>(i);
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = path[i][k] + w * (path[i + 1][k] - path[i][k]);
    return p;
  };
  Vec3 previous = path[0], lo = path[0], hi = path[0], length{0, 0, 0};
  for (double f = step; f <= last + 1e-9; f += step) {
    const Vec3 p = at(std::min(f, last));
    for (int k = 0; k < 3; ++k) {
      length[k] += std::abs(p[k] - previous[k]);
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
    previous = p;
  }
  double strokes = 0.5, largest = 0;
  for (int k = 0; k < 3; ++k) {
    const double range = hi[k] - lo[k];
    largest = std::max(largest, range);
    if (k < 2) strokes = std::max(strokes, length[k] / (2 * std::max(range, kStrokeRange)));
  }
  return std::min(1.0, largest / kActiveRange) * std::log(strokes);
}

}  // namespace motiondb
