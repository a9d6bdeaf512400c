#include "engine/signature.h"

#include <algorithm>
#include <cmath>

#include "engine/motion_features.h"
#include "engine/numeric_limits.h"

namespace motiondb {

const std::vector<std::string>& FeatureSlots() {
  static const std::vector<std::string> kSlots = [] {
    std::vector<std::string> s = {"hips", "spine", "chest", "neck", "head"};
    for (const char* side : {"left_", "right_"}) {
      for (const char* part : {"shoulder", "upper_arm", "lower_arm", "hand", "upper_leg",
                               "lower_leg", "foot", "toe"}) {
        s.push_back(std::string(side) + part);
      }
    }
    return s;
  }();
  return kSlots;
}

bool Signature::HasMotion() const {
  if (joints.empty()) {  // a signature built without per-joint energies: its clusters say
    return !grouping.clusters.empty() && grouping.major().energy > kNoMotionEnergy;
  }
  for (const JointEnergy& e : joints) {
    if (e.energy > kNoMotionEnergy) return true;
  }
  return false;
}

std::vector<std::string> Signature::MajorJointNames() const {
  std::vector<std::string> out;
  if (grouping.clusters.empty() || !HasMotion()) return out;
  for (int j : grouping.major().joints) out.push_back(joint_names[j]);
  return out;
}

Result<Signature> Analyze(const Clip& clip, const AnalysisOptions& options,
                          const Parallelism& parallel) {
  const Motion& m = clip.motion;
  if (m.values.size() !=
      static_cast<std::size_t>(std::max(m.frames, 0)) * std::max(m.channels, 0)) {
    return InvalidArgument("the clip's motion does not match its skeleton's channel layout");
  }
  return Analyze(clip, InMemoryRows(m), options, parallel);
}

Result<Signature> Analyze(const Clip& clip, const MotionRows& rows, const AnalysisOptions& options,
                          const Parallelism& parallel) {
  const Skeleton& sk = clip.skeleton;
  const Motion& m = clip.motion;
  if (sk.joints.empty()) return InvalidArgument("the clip has no joints");
  if (m.channels != sk.channel_count || m.frames < 1 || rows.frames() != m.frames ||
      rows.channels() != m.channels) {
    return InvalidArgument("the clip's motion does not match its skeleton's channel layout");
  }
  MOTIONDB_RETURN_IF_ERROR(ValidateClipNumbers(clip, rows));

  Signature s;
  s.mode = options.energy.mode;
  s.normalization = options.energy.normalization;
  s.requested_clusters = options.grouping.clusters;
  s.frames = m.frames;
  s.frame_time = m.frame_time;
  s.height = sk.Height();
  s.joint_names.reserve(sk.joints.size());
  for (const Joint& j : sk.joints) s.joint_names.push_back(j.name);
  s.mapping = MapSkeleton(sk);
  s.joints = ComputeJointEnergies(clip, rows, options.energy, parallel);

  std::vector<double> energies;
  energies.reserve(s.joints.size());
  for (const JointEnergy& e : s.joints) energies.push_back(e.energy);
  Result<JointGrouping> g = GroupJoints(energies, options.grouping);
  if (!g.ok()) return g.status();
  s.grouping = std::move(g).value();

  for (const std::string& slot : FeatureSlots()) {
    if (std::find(s.mapping.canonical.begin(), s.mapping.canonical.end(), slot) ==
        s.mapping.canonical.end()) {
      s.missing_slots.push_back(slot);
    }
  }
  const MotionFeatures features =
      ComputeMotionFeatures(clip, rows, options.energy, s.mapping, parallel);
  MOTIONDB_RETURN_IF_ERROR(features.status);
  s.features = FlattenFeatures(features);
  // Rows that could not be read gave zeros: the signature is not the clip's.
  MOTIONDB_RETURN_IF_ERROR(rows.status());
  // The rule for numbers (numeric_limits.h) keeps every value finite; this is the backstop that
  // keeps a mistake in that reasoning out of storage and out of every answer.
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    if (!std::isfinite(s.joints[j].energy)) {
      return Internal("analysis gave joint '" + s.joint_names[j] + "' a non-finite energy");
    }
  }
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    for (double v : GroupSpan(s.features, static_cast<FeatureGroup>(g))) {
      if (!std::isfinite(v)) {
        return Internal(std::string("analysis gave a non-finite value in feature group ") +
                        FeatureGroupName(static_cast<FeatureGroup>(g)));
      }
    }
  }
  return s;
}

}  // namespace motiondb
