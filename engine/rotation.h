// Rotation math for BVH joints: quaternions, Euler channel composition, rotation vectors.
// Angles in and out are degrees. Quaternions are unit, (w, x, y, z), and act on column vectors.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "engine/clip.h"

namespace motiondb {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

Quat Multiply(const Quat& a, const Quat& b);      // a * b: apply b first, then a
Quat Conjugate(const Quat& q);                    // the inverse of a unit quaternion
Quat AxisAngleDegrees(int axis, double degrees);  // axis 0 = x, 1 = y, 2 = z
Vec3 Rotate(const Quat& q, const Vec3& v);

// The local rotation of `joint` in one frame row: its rotation channels composed in the order
// they appear on the CHANNELS line (R = R_first * R_second * R_third). Identity if none.
Quat JointRotation(const Skeleton& skeleton, int joint, std::span<const double> frame_row);
// JointRotation of every joint of one frame row, into out (out.size() == skeleton.joints.size()).
// The analysis computes each joint's rotation once per frame with this and shares it between
// energies, forward kinematics and features (sin/cos per channel are most of their cost).
void JointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                    std::span<Quat> out);

// JointRotations of a clip's rows one after another, reusing what did not change since the
// previous row given: a rotation channel whose value is bit for bit the same keeps its sin/cos,
// and a joint whose rotation channels all are keeps its rotation (static roots, fingers that
// never move, joints at rest). The results are those of JointRotations, bit for bit. Keeps a
// reference to `skeleton`, which must outlive it.
class JointRotationSequence {
 public:
  explicit JointRotationSequence(const Skeleton& skeleton);
  // Every joint's rotation in this row (out.size() == skeleton.joints.size()).
  void Next(std::span<const double> frame_row, std::span<Quat> out);

 private:
  struct Channel {
    int column;
    int axis;
  };
  const Skeleton& skeleton_;
  std::vector<Channel> channels_;    // rotation channels, joint by joint, in CHANNELS order
  std::vector<int> first_;           // per joint + 1: its range in channels_
  std::vector<std::uint64_t> bits_;  // per rotation channel: the value last seen
  std::vector<Quat> factor_;         // per rotation channel: AxisAngleDegrees of that value
  std::vector<Quat> joint_;          // per joint: the rotation last computed
  bool started_ = false;
};

// Rotation vector (axis * angle, degrees) of q, using the shortest arc (sign chosen so w >= 0);
// the angle is in [0, 180].
Vec3 RotationVectorDegrees(const Quat& q);

// The value of `degrees` shifted by a whole number of turns into (-180, 180].
double WrapDegrees(double degrees);

}  // namespace motiondb
