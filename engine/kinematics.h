// Forward kinematics: world positions and rotations of every joint and End Site per frame.
// Position channels replace the OFFSET on their axis (METHOD.md §1), on any joint.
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
WorldPose ComputeWorldPose(const Clip& clip, int frame);

// The topmost joint whose position channels change over the clip ("the moving root"), or the
// first root when none changes; -1 for a skeleton without joints. "Topmost" is the smallest
// depth, ties going to the first in file order; "change" is exact: some frame's value differs
// from frame 0's. Bandai clips: Hips (joint_Root is constant zero).
int MovingRootJoint(const Clip& clip);

}  // namespace motiondb
