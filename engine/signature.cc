#include "engine/signature.h"

#include <cmath>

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

std::vector<std::string> Signature::MajorJointNames() const {
  std::vector<std::string> out;
  if (grouping.clusters.empty()) return out;
  for (int j : grouping.major().joints) out.push_back(joint_names[j]);
  return out;
}

Result<Signature> Analyze(const Clip& clip, const AnalysisOptions& options) {
  const Skeleton& sk = clip.skeleton;
  const Motion& m = clip.motion;
  if (sk.joints.empty()) return InvalidArgument("the clip has no joints");
  if (m.channels != sk.channel_count || m.frames < 1 ||
      m.values.size() != static_cast<std::size_t>(m.frames) * m.channels) {
    return InvalidArgument("the clip's motion does not match its skeleton's channel layout");
  }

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
  s.joints = ComputeJointEnergies(clip, options.energy);

  std::vector<double> energies;
  energies.reserve(s.joints.size());
  for (const JointEnergy& e : s.joints) energies.push_back(e.energy);
  Result<JointGrouping> g = GroupJoints(energies, options.grouping);
  if (!g.ok()) return g.status();
  s.grouping = std::move(g).value();

  const auto& slots = FeatureSlots();
  s.features.assign(3 * slots.size(), 0.0);
  for (std::size_t k = 0; k < slots.size(); ++k) {
    int joint = -1;
    for (std::size_t i = 0; i < s.mapping.canonical.size(); ++i) {
      if (s.mapping.canonical[i] == slots[k]) {
        joint = static_cast<int>(i);
        break;
      }
    }
    if (joint < 0) {
      s.missing_slots.push_back(slots[k]);
      continue;
    }
    for (int a = 0; a < 3; ++a) s.features[3 * k + a] = std::log1p(s.joints[joint].per_axis[a]);
  }
  return s;
}

}  // namespace motiondb
