#include "engine/direction_features.h"

#include <algorithm>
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

void TurnSum::Add(const Facing& f) {
  if (any_) {
    const Vec3& a = last_.forward;
    const Vec3& b = f.forward;
    // Signed angle from a to b about +Y: atan2((a x b) . y, a . b), with (a x b) . y =
    // a_z b_x - a_x b_z. Counter-clockwise seen from above (+Y) is a left turn.
    total_ += std::atan2(a[2] * b[0] - a[0] * b[2], a[0] * b[0] + a[2] * b[2]);
  }
  any_ = true;
  last_ = f;
}

double NetTurnRadians(std::span<const Facing> frames) {
  TurnSum sum;
  for (const Facing& f : frames) sum.Add(f);
  return sum.radians();
}

void BodyFrameVelocitySum::Add(const Vec3& root, const Facing& facing) {
  if (n_ > 0) {
    const double dx = root[0] - last_root_[0];
    const double dz = root[2] - last_root_[2];
    const Vec3& f0 = last_facing_.forward;
    const Vec3& f1 = facing.forward;
    const Vec3& l0 = last_facing_.left;
    const Vec3& l1 = facing.left;
    fwd_ += dx * (f0[0] + f1[0]) / 2 + dz * (f0[2] + f1[2]) / 2;
    left_ += dx * (l0[0] + l1[0]) / 2 + dz * (l0[2] + l1[2]) / 2;
  }
  ++n_;
  last_root_ = root;
  last_facing_ = facing;
}

std::array<double, 2> BodyFrameVelocitySum::Velocity(double frame_time, double body_height) const {
  if (n_ < 2 || !(frame_time > 0) || !(body_height > 0)) return {0, 0};
  const double steps = static_cast<double>(n_ - 1);
  const double unit = steps * frame_time * body_height;
  return {fwd_ / unit, left_ / unit};
}

std::array<double, 2> BodyFrameVelocity(std::span<const Vec3> root, std::span<const Facing> frames,
                                        double frame_time, double body_height) {
  const std::size_t n = std::min(root.size(), frames.size());
  BodyFrameVelocitySum sum;
  for (std::size_t i = 0; i < n; ++i) sum.Add(root[i], frames[i]);
  return sum.Velocity(frame_time, body_height);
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
