#include "engine/kinematics.h"

#include <algorithm>
#include <cstddef>
#include <limits>

namespace motiondb {

namespace {

// Joint i's world position and rotation from its parent's, already in out.
void PlaceJoint(const Skeleton& skeleton, std::size_t i, std::span<const double> frame_row,
                const Quat& rotation, WorldPose& out) {
  const Joint& j = skeleton.joints[i];
  Vec3 local = j.offset;
  for (std::size_t k = 0; k < j.channels.size(); ++k) {
    // Position channels replace the OFFSET on their axis, on any joint (docs/method.md §1).
    if (IsPosition(j.channels[k])) local[AxisOf(j.channels[k])] = frame_row[j.first_channel + k];
  }
  if (j.parent < 0) {
    out.joint_positions[i] = local;
    out.joint_rotations[i] = rotation;
  } else {
    const Vec3& p = out.joint_positions[j.parent];
    const Quat& r = out.joint_rotations[j.parent];
    const Vec3 d = Rotate(r, local);
    out.joint_positions[i] = {p[0] + d[0], p[1] + d[1], p[2] + d[2]};
    out.joint_rotations[i] = Multiply(r, rotation);
  }
}

// rotation_of(i) is joint i's local rotation in this frame.
template <typename RotationOf>
void WorldPoseFrom(const Skeleton& skeleton, std::span<const double> frame_row,
                   RotationOf&& rotation_of, WorldPose& out) {
  const std::size_t n = skeleton.joints.size();
  // resize() keeps capacity, so a caller that reuses `out` across frames allocates only once.
  out.joint_positions.resize(n);
  out.joint_rotations.resize(n);
  std::size_t end_sites = 0;
  for (const Joint& j : skeleton.joints) end_sites += j.end_sites.size();
  out.end_site_positions.resize(end_sites);

  std::size_t e = 0;
  for (std::size_t i = 0; i < n; ++i) {
    PlaceJoint(skeleton, i, frame_row, rotation_of(i), out);
    const Vec3& p = out.joint_positions[i];
    for (const Vec3& site : skeleton.joints[i].end_sites) {
      const Vec3 d = Rotate(out.joint_rotations[i], site);
      out.end_site_positions[e++] = {p[0] + d[0], p[1] + d[1], p[2] + d[2]};
    }
  }
}

}  // namespace

void ComputeWorldPose(const Skeleton& skeleton, std::span<const double> frame_row, WorldPose& out) {
  WorldPoseFrom(
      skeleton, frame_row,
      [&](std::size_t i) { return JointRotation(skeleton, static_cast<int>(i), frame_row); }, out);
}

void ComputeWorldPose(const Skeleton& skeleton, std::span<const double> frame_row,
                      std::span<const Quat> local_rotations, WorldPose& out) {
  WorldPoseFrom(
      skeleton, frame_row, [&](std::size_t i) { return local_rotations[i]; }, out);
}

std::vector<int> WithAncestors(const Skeleton& skeleton, std::span<const int> joints) {
  std::vector<char> keep(skeleton.joints.size(), 0);
  for (int j : joints) {
    for (int i = j; i >= 0 && !keep[i]; i = skeleton.joints[i].parent) keep[i] = 1;
  }
  std::vector<int> out;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

WorldPose ComputeWorldPose(const Clip& clip, int frame) {
  WorldPose pose;
  ComputeWorldPose(clip.skeleton, clip.motion.frame(frame), pose);
  return pose;
}

int MovingRootJoint(const Clip& clip) {
  const Motion& m = clip.motion;
  return MovingRootJointOf(clip.skeleton, m.frames, [&](int f, int c) { return m.at(f, c); });
}

double CharacterHeight(const Clip& clip, int frame, int up_axis) {
  if (frame < 0 || frame >= clip.motion.frames || clip.skeleton.joints.empty()) return 0;
  if (up_axis < 0 || up_axis > 2) return 0;
  const WorldPose pose = ComputeWorldPose(clip, frame);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* points : {&pose.joint_positions, &pose.end_site_positions}) {
    for (const Vec3& p : *points) {
      lo = std::min(lo, p[up_axis]);
      hi = std::max(hi, p[up_axis]);
    }
  }
  return hi - lo;
}

}  // namespace motiondb
