// A clip's signature: everything the analysis derives from it that similarity search and edit
// recommendation need, and that storage persists (with the settings and engine version that
// produced it, so old rows can be recomputed).
#pragma once

#include <string>
#include <vector>

#include "engine/clip.h"
#include "engine/energy.h"
#include "engine/grouping.h"
#include "engine/joint_mapping.h"
#include "engine/parallel.h"
#include "engine/status.h"

namespace motiondb {

// Bumped whenever a change alters any number in a Signature for the same input and options.
// 2: features became the ranking feature groups of motion_features.h (203 values).
// 3: kTravel gained the speed change (3 values), kContact (foot ground contact) and kStance
//    were appended: 208 values. Stored version-2 rows have another settings key (storage keys
//    signatures by version) and are recomputed; a 203-value vector still ranks by its energy
//    and distribution groups only (motion_features.h GroupSpan).
// 4: kTurn, kHeading and kStrokes (direction and rhythm) appended: 213 values. Stored
//    version-3 rows are recomputed by the signature backfill; a 208-value vector still ranks by
//    its seven version-3 groups (GroupSpan).
// 5: the rotation math runs in SIMD lanes (rotation.h RotationBlocks: Highway sin, cos and
//    atan, <= 3 ULP) and the feature smoothing sums each window directly: the same features,
//    different last bits (docs/method.md, implementation notes). Stored version-4 rows are
//    recomputed by the signature backfill.
inline constexpr int kSignatureVersion = 5;

struct AnalysisOptions {
  EnergyOptions energy;
  GroupingOptions grouping;
};

struct Signature {
  int version = kSignatureVersion;
  EnergyMode mode = EnergyMode::kRotvec;
  EnergyNormalization normalization = EnergyNormalization::kPerSecond;
  int requested_clusters = 0;  // as asked (0 = auto)

  int frames = 0;
  double frame_time = 0.0;
  int height = 0;  // H

  std::vector<std::string> joint_names;  // per joint, file order
  JointMapping mapping;                  // canonical names per joint
  std::vector<JointEnergy> joints;       // per joint
  JointGrouping grouping;

  // A fixed-length vector of ranking features, independent of the rig, for distance and
  // indexes: FlattenFeatures(ComputeMotionFeatures(clip, energy options, mapping)), the groups
  // of motion_features.h in order (kSignatureVersion 4 and 5: FlatFeatureSize() = 213 values; the
  // first 63 are the per-axis energy of each FeatureSlots() slot, of the clip smoothed by
  // SmoothForFeatures; version 1 stored log1p of the unsmoothed energies). A slot the rig does not
  // have is 0 and listed in missing_slots.
  std::vector<double> features;
  std::vector<std::string> missing_slots;  // canonical slot names absent from this rig

  // False for a clip without motion (grouping.h kNoMotionEnergy: no joint energy above it; for
  // a signature without per-joint energies, its major group's mean): it has no major group.
  bool HasMotion() const;
  // Names of the major group's joints, in file order; empty without motion.
  std::vector<std::string> MajorJointNames() const;
};

// The canonical joint slots of Signature::features, in layout order: hips, spine, chest,
// neck, head, then for left_ and right_: shoulder, upper_arm, lower_arm, hand, upper_leg,
// lower_leg, foot, toe (21 slots, 63 features).
const std::vector<std::string>& FeatureSlots();

// Energies (options.energy), grouping (options.grouping), canonical mapping and features
// (motion_features.h).
// A clip with no joints, a motion whose size does not match its skeleton, or a number outside
// the rule of numeric_limits.h (ValidateClipNumbers names the joint, channel and frame) is
// kInvalidArgument. Every energy and feature of the result is finite.
// With parallel.threads > 1 the long passes run on several threads (parallel.h): the same
// signature, bit for bit, for any thread count.
Result<Signature> Analyze(const Clip& clip, const AnalysisOptions& options = {},
                          const Parallelism& parallel = {});
// The same, of `rows`: clip gives the skeleton, frame count and rate (clip.motion's values
// may be empty: a clip too large to hold, whose parse wrote its rows to a MotionSpill); a
// failed read of the rows is its error.
Result<Signature> Analyze(const Clip& clip, const MotionRows& rows,
                          const AnalysisOptions& options = {}, const Parallelism& parallel = {});

}  // namespace motiondb
