// Rotation math for BVH joints: quaternions, Euler channel composition, rotation vectors.
// Angles in and out are degrees. Quaternions are unit, (w, x, y, z), and act on column vectors.
#pragma once

#include <span>

#include "engine/clip.h"

namespace motiondb {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

Quat Multiply(const Quat& a, const Quat& b);  // a * b: apply b first, then a
Quat Conjugate(const Quat& q);                 // the inverse of a unit quaternion
Quat AxisAngleDegrees(int axis, double degrees);  // axis 0 = x, 1 = y, 2 = z
Vec3 Rotate(const Quat& q, const Vec3& v);

// The local rotation of `joint` in one frame row: its rotation channels composed in the order
// they appear on the CHANNELS line (R = R_first * R_second * R_third). Identity if none.
Quat JointRotation(const Skeleton& skeleton, int joint, std::span<const double> frame_row);

// Rotation vector (axis * angle, degrees) of q, using the shortest arc (sign chosen so w >= 0);
// the angle is in [0, 180].
Vec3 RotationVectorDegrees(const Quat& q);

// The value of `degrees` shifted by a whole number of turns into (-180, 180].
double WrapDegrees(double degrees);

}  // namespace motiondb
