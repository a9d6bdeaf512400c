// The in-memory motion clip: a skeleton (hierarchy, offsets, channel layout) and its motion
// (one contiguous frames x channels array of doubles).
//
// Conventions, stated once for the whole engine:
// - Angles are in degrees, as BVH stores them. Lengths are in the file's own units.
// - Frames are 0-based. frame_time is seconds per frame.
// - Rotation channels of a joint compose in the order they appear on its CHANNELS line:
//   "Zrotation Xrotation Yrotation" means R = Rz(z) * Rx(x) * Ry(y), acting on column vectors.
// - Position channels REPLACE the joint's OFFSET on its axis (docs/method.md §1); an axis without a
//   position channel keeps the OFFSET value.
// - The up axis is Y unless a caller says otherwise.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace motiondb {

using Vec3 = std::array<double, 3>;

enum class ChannelType : std::uint8_t {
  kXposition = 0,
  kYposition = 1,
  kZposition = 2,
  kXrotation = 3,
  kYrotation = 4,
  kZrotation = 5,
};

inline bool IsRotation(ChannelType c) { return static_cast<int>(c) >= 3; }
inline bool IsPosition(ChannelType c) { return static_cast<int>(c) < 3; }
// 0 = x, 1 = y, 2 = z.
inline int AxisOf(ChannelType c) { return static_cast<int>(c) % 3; }
// "Xposition" ... "Zrotation", as written in BVH.
const char* ChannelName(ChannelType c);

// One ROOT or JOINT. End Sites are not joints: they are kept on their parent (end_sites).
struct Joint {
  std::string name;  // byte for byte as in the file (may contain ':' '.' '-')
  int parent = -1;   // index into Skeleton::joints, -1 for a ROOT
  int depth = 0;     // 0 for a ROOT, parent's depth + 1 otherwise
  Vec3 offset{0, 0, 0};
  std::vector<ChannelType> channels;  // in file order
  int first_channel = 0;              // column of channels[0] in a frame row
  // OFFSETs of End Site children, in file order. Each End Site has depth = depth + 1.
  std::vector<Vec3> end_sites;
};

// The hierarchy. joints are in file (pre-)order, so a parent always comes before its
// children, and the column layout of a frame row is the concatenation of the joints' channels.
struct Skeleton {
  std::vector<Joint> joints;
  int channel_count = 0;

  // Height of the tree counting End Site nodes: the largest depth of any joint or End Site
  // (docs/method.md §2). A skeleton with no joints has height 0.
  int Height() const;
  // Index of the joint with this exact name, or -1.
  int FindJoint(std::string_view name) const;
  // Column of the channel of `joint` with this type, or -1 if the joint has no such channel.
  // Test-only: no caller in the service.
  int ChannelColumn(int joint, ChannelType type) const;
};

// Motion samples: frames x channels, row-major, contiguous.
struct Motion {
  int frames = 0;
  int channels = 0;
  double frame_time = 0.0;     // seconds per frame, > 0
  std::vector<double> values;  // size frames * channels

  double at(int frame, int channel) const {
    return values[static_cast<std::size_t>(frame) * channels + channel];
  }
  double& at(int frame, int channel) {
    return values[static_cast<std::size_t>(frame) * channels + channel];
  }
  std::span<const double> frame(int f) const {
    return {values.data() + static_cast<std::size_t>(f) * channels,
            static_cast<std::size_t>(channels)};
  }
  std::span<double> frame(int f) {
    return {values.data() + static_cast<std::size_t>(f) * channels,
            static_cast<std::size_t>(channels)};
  }
  double DurationSeconds() const { return frames > 1 ? (frames - 1) * frame_time : 0.0; }
};

// A clip is movable but not copyable by accident: motion arrays can be large.
struct Clip {
  Skeleton skeleton;
  Motion motion;

  Clip() = default;
  Clip(Clip&&) = default;
  Clip& operator=(Clip&&) = default;
  Clip(const Clip&) = delete;
  Clip& operator=(const Clip&) = delete;
  // An explicit deep copy, for the rare place that needs one.
  Clip Copy() const {
    Clip c;
    c.skeleton = skeleton;
    c.motion = motion;
    return c;
  }
};

}  // namespace motiondb
