// Canonical joint names, so clips of different rigs can be compared (METHOD.md §4).
//
// Each known rig family's joint names map onto one canonical vocabulary ("hips", "spine",
// "chest", "neck", "head", "left_shoulder", "left_upper_arm", "left_lower_arm", "left_hand",
// "left_upper_leg", "left_lower_leg", "left_foot", "left_toe", and right_ ... likewise, plus
// finger and extra-spine names where a rig has them). Unknown names map to "".
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/clip.h"

namespace motiondb {

struct JointMapping {
  std::string rig;                     // "cmu", "mixamo", "bandai", "iclone", "games105", ...
                                       // or "generic" when only common names matched
  std::vector<std::string> canonical;  // per joint of the skeleton; "" when not mapped
};

// Canonical name for one joint name, regardless of rig ("" if unknown). Prefixes such as
// "mixamorig:" and "CC_Base_" are understood.
std::string CanonicalJointName(std::string_view joint_name);

// Maps every joint of the skeleton and names the rig family it recognises.
JointMapping MapSkeleton(const Skeleton& skeleton);

}  // namespace motiondb
