// World positions of some joints in every frame of a RotationBlocks block (rotation.h), with SIMD
// lanes over the frames (kinematics_simd.h). The features read a few joints' positions in every
// frame; placing them a block at a time costs a fraction of placing them frame by frame.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "engine/clip.h"
#include "engine/rotation.h"
#include "engine/rotation_simd.h"

namespace motiondb {

// For each frame of the block, the positions are those of ComputeWorldPose (kinematics.h) with
// the block's rotations and rows, bit for bit.
class PoseBlocks {
 public:
  // Places `joints` (any order, -1 entries ignored) and their ancestors.
  PoseBlocks(const Skeleton& skeleton, std::span<const int> joints);
  PoseBlocks(const PoseBlocks&) = delete;
  PoseBlocks& operator=(const PoseBlocks&) = delete;

  // Places the joints in every frame of the block `rotations` last computed.
  void Compute(const RotationBlocks& rotations);
  // The world position of `joint` (one of the joints given) in frame first_frame() + i of that
  // block, 0 <= i < frame_count().
  Vec3 position(int joint, int i) const {
    const Placed& s = placed_[static_cast<std::size_t>(slot_[static_cast<std::size_t>(joint)])];
    return {s.p[0][i], s.p[1][i], s.p[2][i]};
  }

 private:
  // Lanes per array: the block's frames, padded to the SIMD lane multiple.
  static constexpr std::size_t kLanes = (RotationBlocks::kFrames + simd::kLaneMultiple - 1) /
                                        simd::kLaneMultiple * simd::kLaneMultiple;
  struct Placed {
    int joint = 0;
    int parent_slot = -1;                     // -1 for a ROOT
    std::vector<std::array<int, 2>> columns;  // position channels: {axis, column}, file order
    std::vector<double> local;                // 3 x kLanes: the local translation per frame
    std::vector<double> world;                // 7 x kLanes: rotation w x y z, position x y z
    std::array<const double*, 4> q{};         // the world rotation (for a ROOT, the local one)
    std::array<const double*, 3> p{};         // the world position
  };
  std::vector<int> slot_;  // per joint of the skeleton: its index in placed_, or -1
  std::vector<Placed> placed_;
};

}  // namespace motiondb
