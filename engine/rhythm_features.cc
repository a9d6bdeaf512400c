#include "engine/rhythm_features.h"

#include <algorithm>
#include <cmath>

namespace motiondb {

double StrokeMeasure(std::span<const Vec3> path) {
  if (path.size() < 2) return 0;
  Vec3 lo = path[0], hi = path[0], length{0, 0, 0};
  for (std::size_t i = 1; i < path.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      length[k] += std::abs(path[i][k] - path[i - 1][k]);
      lo[k] = std::min(lo[k], path[i][k]);
      hi[k] = std::max(hi[k], path[i][k]);
    }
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
