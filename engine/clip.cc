#include "engine/clip.h"

#include <algorithm>

namespace motiondb {

const char* ChannelName(ChannelType c) {
  switch (c) {
    case ChannelType::kXposition:
      return "Xposition";
    case ChannelType::kYposition:
      return "Yposition";
    case ChannelType::kZposition:
      return "Zposition";
    case ChannelType::kXrotation:
      return "Xrotation";
    case ChannelType::kYrotation:
      return "Yrotation";
    case ChannelType::kZrotation:
      return "Zrotation";
  }
  return "?";
}

int Skeleton::Height() const {
  int h = 0;
  for (const Joint& j : joints) {
    h = std::max(h, j.depth);
    if (!j.end_sites.empty()) h = std::max(h, j.depth + 1);
  }
  return h;
}

int Skeleton::FindJoint(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int Skeleton::ChannelColumn(int joint, ChannelType type) const {
  const Joint& j = joints[joint];
  for (std::size_t k = 0; k < j.channels.size(); ++k) {
    if (j.channels[k] == type) return j.first_channel + static_cast<int>(k);
  }
  return -1;
}

}  // namespace motiondb
