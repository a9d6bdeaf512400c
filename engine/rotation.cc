#include "engine/rotation.h"

#include <bit>
#include <cmath>
#include <numbers>

namespace motiondb {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
}  // namespace

Quat Multiply(const Quat& a, const Quat& b) {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat Conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

Quat AxisAngleDegrees(int axis, double degrees) {
  const double half = 0.5 * degrees * kDegToRad;
  Quat q{std::cos(half), 0, 0, 0};
  const double s = std::sin(half);
  if (axis == 0) q.x = s;
  if (axis == 1) q.y = s;
  if (axis == 2) q.z = s;
  return q;
}

Vec3 Rotate(const Quat& q, const Vec3& v) {
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const double ux = q.x, uy = q.y, uz = q.z;
  const double cx = uy * v[2] - uz * v[1];
  const double cy = uz * v[0] - ux * v[2];
  const double cz = ux * v[1] - uy * v[0];
  const double ccx = uy * cz - uz * cy;
  const double ccy = uz * cx - ux * cz;
  const double ccz = ux * cy - uy * cx;
  return {v[0] + 2 * (q.w * cx + ccx), v[1] + 2 * (q.w * cy + ccy), v[2] + 2 * (q.w * cz + ccz)};
}

Quat JointRotation(const Skeleton& skeleton, int joint, std::span<const double> frame_row) {
  const Joint& j = skeleton.joints[joint];
  Quat q;
  for (std::size_t k = 0; k < j.channels.size(); ++k) {
    const ChannelType c = j.channels[k];
    if (!IsRotation(c)) continue;
    q = Multiply(q, AxisAngleDegrees(AxisOf(c), frame_row[j.first_channel + k]));
  }
  return q;
}

void JointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                    std::span<Quat> out) {
  for (std::size_t i = 0; i < skeleton.joints.size(); ++i) {
    out[i] = JointRotation(skeleton, static_cast<int>(i), frame_row);
  }
}

JointRotationSequence::JointRotationSequence(const Skeleton& skeleton) : skeleton_(skeleton) {
  first_.reserve(skeleton.joints.size() + 1);
  for (const Joint& j : skeleton.joints) {
    first_.push_back(static_cast<int>(channels_.size()));
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (IsRotation(j.channels[k])) {
        channels_.push_back({j.first_channel + static_cast<int>(k), AxisOf(j.channels[k])});
      }
    }
  }
  first_.push_back(static_cast<int>(channels_.size()));
  bits_.resize(channels_.size());
  factor_.resize(channels_.size());
  joint_.resize(skeleton.joints.size());
}

void JointRotationSequence::Next(std::span<const double> frame_row, std::span<Quat> out) {
  for (std::size_t i = 0; i < joint_.size(); ++i) {
    bool changed = !started_;
    for (int c = first_[i]; c < first_[i + 1]; ++c) {
      // Bits, not ==: -0.0 == 0.0 but their sines differ in sign.
      const std::uint64_t bits = std::bit_cast<std::uint64_t>(frame_row[channels_[c].column]);
      if (!started_ || bits != bits_[c]) {
        bits_[c] = bits;
        factor_[c] = AxisAngleDegrees(channels_[c].axis, frame_row[channels_[c].column]);
        changed = true;
      }
    }
    if (changed) {
      // Composed exactly as JointRotation does: from the identity, in CHANNELS order.
      Quat q;
      for (int c = first_[i]; c < first_[i + 1]; ++c) q = Multiply(q, factor_[c]);
      joint_[i] = q;
    }
    out[i] = joint_[i];
  }
  started_ = true;
}

Vec3 RotationVectorDegrees(const Quat& in) {
  Quat q = in;
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};
  const double s = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  if (s < 1e-300) return {0, 0, 0};
  // atan2 is accurate for both small and large angles, unlike acos(w).
  const double angle = 2.0 * std::atan2(s, q.w) * kRadToDeg;
  const double k = angle / s;
  return {q.x * k, q.y * k, q.z * k};
}

double WrapDegrees(double degrees) {
  // Already in range (the usual frame-to-frame step): fmod would return it unchanged.
  if (degrees > -180.0 && degrees <= 180.0) return degrees;
  double r = std::fmod(degrees, 360.0);  // (-360, 360)
  if (r <= -180.0) r += 360.0;
  if (r > 180.0) r -= 360.0;
  return r;
}

}  // namespace motiondb
