// Forward kinematics: world positions and rotations of every joint and End Site per frame.
// Position channels replace the OFFSET on their axis (docs/method.md §1), on any joint.
#pragma once

#include <span>
#include <vector>

#include "engine/clip.h"
#include "engine/rotation.h"

namespace motiondb {

struct WorldPose {
  std::vector<Vec3> joint_positions;     // per joint
  std::vector<Quat> joint_rotations;     // per joint, world orientation
  std::vector<Vec3> end_site_positions;  // every End Site, in joint order then file order
};

// The pose of one frame row (size skeleton.channel_count). A ROOT stands at its local
// translation; a child at parent position + parent rotation * local translation, with world
// rotation parent rotation * local rotation. `out` is resized, never shrunk in capacity, so a
// caller reusing it across frames does not allocate per frame.
void ComputeWorldPose(const Skeleton& skeleton, std::span<const double> frame_row, WorldPose& out);
// The same pose from the frame's local rotations already computed (JointRotations of the same
// row, local_rotations.size() == skeleton.joints.size()): identical results, no sin/cos.
void ComputeWorldPose(const Skeleton& skeleton, std::span<const double> frame_row,
                      std::span<const Quat> local_rotations, WorldPose& out);
WorldPose ComputeWorldPose(const Clip& clip, int frame);
// `joints` (any order, -1 entries ignored) and all their ancestors, ascending.
std::vector<int> WithAncestors(const Skeleton& skeleton, std::span<const int> joints);

// The topmost joint whose position channels change over the clip ("the moving root"), or the
// first root when none changes; -1 for a skeleton without joints. "Topmost" is the smallest
// depth, ties going to the first in file order; "change" is exact: some frame's value differs
// from frame 0's. Bandai clips: Hips (joint_Root is constant zero).
int MovingRootJoint(const Clip& clip);
// The same over any `frames` frames whose channel values `value(frame, column)` gives (the
// features' smoothed motion, which is never held whole).
template <typename Value>
int MovingRootJointOf(const Skeleton& s, int frames, const Value& value) {
  int best = -1;
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const Joint& j = s.joints[i];
    if (best >= 0 && j.depth >= s.joints[best].depth) continue;
    bool moves = false;
    for (std::size_t k = 0; k < j.channels.size() && !moves; ++k) {
      if (!IsPosition(j.channels[k])) continue;
      const int column = j.first_channel + static_cast<int>(k);
      const double first = value(0, column);
      for (int f = 1; f < frames && !moves; ++f) moves = value(f, column) != first;
    }
    if (moves) best = static_cast<int>(i);
  }
  if (best >= 0) return best;
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    if (s.joints[i].parent < 0) return static_cast<int>(i);
  }
  return -1;
}

// The character's height: the extent (max - min) along `up_axis` (0 x, 1 y, 2 z) of the joint
// and End Site positions of `frame`'s pose, in the file's length units. 0 for a frame outside
// the clip or a skeleton without joints.
double CharacterHeight(const Clip& clip, int frame = 0, int up_axis = 1);

}  // namespace motiondb
