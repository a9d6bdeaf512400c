#include "engine/pose_blocks.h"

#include <algorithm>

#include "engine/kinematics.h"
#include "engine/kinematics_simd.h"

namespace motiondb {

PoseBlocks::PoseBlocks(const Skeleton& skeleton, std::span<const int> joints)
    : slot_(skeleton.joints.size(), -1) {
  // Ascending with the ancestors: every parent is placed before its children.
  const std::vector<int> ordered = WithAncestors(skeleton, joints);
  placed_.reserve(ordered.size());
  for (int j : ordered) {
    const Joint& joint = skeleton.joints[static_cast<std::size_t>(j)];
    Placed s;
    s.joint = j;
    s.parent_slot = joint.parent < 0 ? -1 : slot_[static_cast<std::size_t>(joint.parent)];
    s.local.resize(3 * kLanes);
    for (int a = 0; a < 3; ++a) {
      std::fill_n(s.local.begin() + static_cast<std::ptrdiff_t>(a * kLanes), kLanes,
                  joint.offset[a]);
    }
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      if (!IsPosition(joint.channels[k])) continue;
      s.columns.push_back({AxisOf(joint.channels[k]), joint.first_channel + static_cast<int>(k)});
    }
    for (int a = 0; a < 3; ++a) s.p[a] = s.local.data() + a * kLanes;  // a ROOT stands there
    if (joint.parent >= 0) {
      s.world.resize(7 * kLanes);
      for (int c = 0; c < 4; ++c) s.q[c] = s.world.data() + c * kLanes;
      for (int a = 0; a < 3; ++a) s.p[a] = s.world.data() + (4 + a) * kLanes;
    }
    slot_[static_cast<std::size_t>(j)] = static_cast<int>(placed_.size());
    placed_.push_back(std::move(s));
  }
}

void PoseBlocks::Compute(const RotationBlocks& rotations) {
  const int count = rotations.frame_count();
  for (Placed& s : placed_) {
    // Position channels replace the OFFSET on their axis; lanes past the block repeat its last
    // frame.
    for (std::size_t i = 0; i < kLanes && !s.columns.empty(); ++i) {
      const std::span<const double> row = rotations.row(std::min(static_cast<int>(i), count - 1));
      for (const auto& [axis, column] : s.columns) {
        s.local[static_cast<std::size_t>(axis) * kLanes + i] =
            row[static_cast<std::size_t>(column)];
      }
    }
    std::array<const double*, 4> local_q;
    for (int c = 0; c < 4; ++c) local_q[c] = rotations.rotation_lanes(s.joint, c);
    if (s.parent_slot < 0) {
      s.q = local_q;
      continue;
    }
    const Placed& parent = placed_[static_cast<std::size_t>(s.parent_slot)];
    const std::array<const double*, 3> local_p = {s.local.data(), s.local.data() + kLanes,
                                                  s.local.data() + 2 * kLanes};
    std::array<double*, 4> q;
    std::array<double*, 3> p;
    for (int c = 0; c < 4; ++c) q[c] = s.world.data() + c * kLanes;
    for (int a = 0; a < 3; ++a) p[a] = s.world.data() + (4 + a) * kLanes;
    simd::PlaceChildJoint(parent.q.data(), parent.p.data(), local_q.data(), local_p.data(), kLanes,
                          q.data(), p.data());
  }
}

}  // namespace motiondb
