// Canonical joint names, so clips of different rigs can be compared (docs/method.md §4).
//
// Each known rig family's joint names map onto one canonical vocabulary ("hips", "spine",
// "chest", "neck", "head", "left_shoulder", "left_upper_arm", "left_lower_arm", "left_hand",
// "left_upper_leg", "left_lower_leg", "left_foot", "left_toe", and right_ ... likewise, plus
// finger and extra-spine names where a rig has them). Unknown names map to "".
//
// The full vocabulary: root (an extra node above the hips: joint_Root, RL_BoneRoot), hips,
// pelvis, spine, chest, upper_chest, upper_chest2, neck, upper_neck, head; and per side
// (left_/right_): hip_joint (CMU LHipJoint), upper_leg, lower_leg, foot, toe, shoulder (the
// clavicle / collar), upper_arm, lower_arm, hand, eye, finger_base, fingers, thumb1..4,
// index1..4, middle1..4, ring1..4, pinky1..4. Twist, share and facial bones stay "".
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/clip.h"

namespace motiondb {

struct JointMapping {
  std::string rig;                     // "cmu", "mixamo", "bandai", "iclone", "games105",
                                       // "generic" when only common names matched, or
                                       // "unknown" when no joint was mapped
  std::vector<std::string> canonical;  // per joint of the skeleton; "" when not mapped.
                                       // Unique: if two joints would get one name, the first
                                       // in file order keeps it and the other gets "".
};

// Canonical name for one joint name, regardless of rig ("" if unknown). Prefixes such as
// "mixamorig:" and "CC_Base_" are understood. Test-only: the service maps whole skeletons
// (MapSkeleton); the tests check the name table through this.
std::string CanonicalJointName(std::string_view joint_name);

// Maps every joint of the skeleton and names the rig family it recognises. Unlike
// CanonicalJointName it uses the whole skeleton as context: with a CMU LowerBack, Spine and
// Spine1 are chest and upper_chest; with a collar on that side, "Shoulder" is the upper arm.
JointMapping MapSkeleton(const Skeleton& skeleton);

}  // namespace motiondb
