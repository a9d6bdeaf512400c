#include "engine/mirror.h"

#include <array>
#include <cmath>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/joint_mapping.h"

namespace motiondb {
namespace {

// partner[j]: the joint on the other side of j, or -1.
std::vector<int> Partners(const Skeleton& skeleton) {
  const JointMapping mapping = MapSkeleton(skeleton);
  std::unordered_map<std::string, int> by_name;
  for (std::size_t j = 0; j < mapping.canonical.size(); ++j) {
    if (!mapping.canonical[j].empty()) by_name[mapping.canonical[j]] = static_cast<int>(j);
  }
  std::vector<int> partner(skeleton.joints.size(), -1);
  for (std::size_t j = 0; j < mapping.canonical.size(); ++j) {
    const std::string& name = mapping.canonical[j];
    std::string other;
    if (name.rfind("left_", 0) == 0) {
      other = "right_" + name.substr(5);
    } else if (name.rfind("right_", 0) == 0) {
      other = "left_" + name.substr(6);
    } else {
      continue;
    }
    auto it = by_name.find(other);
    if (it != by_name.end()) partner[j] = it->second;
  }
  return partner;
}

int LateralAxisOf(const Skeleton& skeleton, const std::vector<int>& partner) {
  std::array<double, 3> apart{0, 0, 0};
  bool any = false;
  for (std::size_t j = 0; j < partner.size(); ++j) {
    if (partner[j] < 0) continue;
    any = true;
    const Vec3& a = skeleton.joints[j].offset;
    const Vec3& b = skeleton.joints[static_cast<std::size_t>(partner[j])].offset;
    // Mirror images differ in sign on the lateral axis and agree on the others.
    for (int k = 0; k < 3; ++k) apart[k] += std::abs(a[k] - b[k]);
  }
  if (!any) return -1;
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (apart[k] > apart[axis]) axis = k;
  }
  return axis;
}

}  // namespace

int LateralAxis(const Skeleton& skeleton) { return LateralAxisOf(skeleton, Partners(skeleton)); }

Result<Clip> MirrorClip(const Clip& clip) {
  const Skeleton& sk = clip.skeleton;
  const std::vector<int> partner = Partners(sk);
  const int lateral = LateralAxisOf(sk, partner);
  if (lateral < 0) {
    return InvalidArgument(
        "cannot mirror: the skeleton has no left/right joint pair with canonical names "
        "(engine/joint_mapping.h)");
  }
  // source[c]: the column channel c reads from; negate[c]: whether it is reflected.
  const std::size_t channels = static_cast<std::size_t>(sk.channel_count);
  std::vector<int> source(channels);
  std::vector<bool> negate(channels, false);
  for (std::size_t j = 0; j < sk.joints.size(); ++j) {
    const Joint& joint = sk.joints[j];
    const Joint& from = partner[j] >= 0 ? sk.joints[static_cast<std::size_t>(partner[j])] : joint;
    if (from.channels != joint.channels) {
      return InvalidArgument("cannot mirror: joints \"" + joint.name + "\" and \"" + from.name +
                             "\" are a left/right pair with different CHANNELS");
    }
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      const std::size_t c = static_cast<std::size_t>(joint.first_channel) + k;
      source[c] = from.first_channel + static_cast<int>(k);
      const ChannelType type = joint.channels[k];
      negate[c] = IsPosition(type) ? AxisOf(type) == lateral : AxisOf(type) != lateral;
    }
  }
  Clip out = clip.Copy();
  const std::size_t frames = static_cast<std::size_t>(clip.motion.frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const double* in = clip.motion.values.data() + f * channels;
    double* row = out.motion.values.data() + f * channels;
    for (std::size_t c = 0; c < channels; ++c) {
      const double v = in[source[c]];
      row[c] = negate[c] ? -v : v;
    }
  }
  return out;
}

}  // namespace motiondb
