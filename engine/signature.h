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
#include "engine/status.h"

namespace motiondb {

// Bumped whenever a change alters any number in a Signature for the same input and options.
inline constexpr int kSignatureVersion = 1;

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

  // A fixed-length vector of ranking features (see similarity.h), for distance and indexes.
  std::vector<double> features;

  // Names of the major group's joints, in file order.
  std::vector<std::string> MajorJointNames() const;
};

Result<Signature> Analyze(const Clip& clip, const AnalysisOptions& options = {});

}  // namespace motiondb
