#include "engine/direction_features.h"

#include <cmath>
#include <numbers>

namespace motiondb {

std::optional<Facing> FacingOf(const std::optional<std::pair<Vec3, Vec3>>& hips,
                               const std::optional<std::pair<Vec3, Vec3>>& shoulders) {
  if (!hips && !shoulders) return std::nullopt;
  double x = 0, z = 0;
  for (const auto* pair : {&hips, &shoulders}) {
    if (!*pair) continue;
    x += (*pair)->first[0] - (*pair)->second[0];
    z += (*pair)->first[2] - (*pair)->second[2];
  }
  const double norm = std::hypot(x, z);
  if (!(norm > 0)) return std::nullopt;
  Facing f;
  f.left = {x / norm, 0, z / norm};
  // left x up, with up = (0, 1, 0): (-left_z, 0, left_x).
  f.forward = {-f.left[2], 0, f.left[0]};
  return f;
}

double NetTurnRadians(std::span<const Facing> frames) {
  double total = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const Vec3& a = frames[i - 1].forward;
    const Vec3& b = frames[i].forward;
    // Signed angle from a to b about +Y: atan2((a x b) . y, a . b), with (a x b) . y =
    // a_z b_x - a_x b_z. Counter-clockwise seen from above (+Y) is a left turn.
    total += std::atan2(a[2] * b[0] - a[0] * b[2], a[0] * b[0] + a[2] * b[2]);
  }
  return total;
}

std::array<double, 2> BodyFrameVelocity(std::span<const Vec3> root, std::span<const Facing> frames,
                                        double frame_time, double body_height) {
  const std::size_t n = std::min(root.size(), frames.size());
  if (n < 2 || !(frame_time > 0) || !(body_height > 0)) return {0, 0};
  double fwd = 0, left = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const double dx = root[i][0] - root[i - 1][0];
    const double dz = root[i][2] - root[i - 1][2];
    const Vec3& f0 = frames[i - 1].forward;
    const Vec3& f1 = frames[i].forward;
    const Vec3& l0 = frames[i - 1].left;
    const Vec3& l1 = frames[i].left;
    fwd += dx * (f0[0] + f1[0]) / 2 + dz * (f0[2] + f1[2]) / 2;
    left += dx * (l0[0] + l1[0]) / 2 + dz * (l0[2] + l1[2]) / 2;
  }
  const double steps = static_cast<double>(n - 1);
  const double unit = steps * frame_time * body_height;
  return {fwd / unit, left / unit};
}

std::array<double, 2> HeadingDirection(const std::array<double, 2>& v) {
  const double d = std::max(std::hypot(v[0], v[1]), kHeadingSpeed);
  return {v[0] / d, v[1] / d};
}

Vec3 ToBodyFrame(const Vec3& point, const Vec3& origin, const Facing& facing, double body_height) {
  const Vec3 d = {(point[0] - origin[0]) / body_height, (point[1] - origin[1]) / body_height,
                  (point[2] - origin[2]) / body_height};
  return {d[0] * facing.forward[0] + d[2] * facing.forward[2],
          d[0] * facing.left[0] + d[2] * facing.left[2], d[1]};
}

}  // namespace motiondb
