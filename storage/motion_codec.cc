#include "storage/motion_codec.h"

#include "storage/byte_io.h"

namespace motiondb {

namespace {
constexpr std::uint8_t kFloat64 = 0;
// Bytes of the smallest possible joint record: name length, parent, offset, channel count,
// end-site count.
constexpr std::size_t kMinJointBytes = 4 + 4 + 24 + 1 + 4;

Status Corrupt(const std::string& what) { return Internal("corrupt " + what + " blob"); }
}  // namespace

Result<std::string> EncodeMotion(const Motion& motion) {
  if (motion.frames < 0 || motion.channels < 0 ||
      motion.values.size() != static_cast<std::size_t>(motion.frames) * motion.channels) {
    return InvalidArgument("motion has " + std::to_string(motion.values.size()) +
                           " values, expected frames * channels = " +
                           std::to_string(motion.frames) + " * " + std::to_string(motion.channels));
  }
  ByteWriter w;
  w.Reserve(2 + 4 + 4 + 8 + motion.values.size() * sizeof(double));
  w.U8(kMotionCodecVersion);
  w.U8(kFloat64);
  w.U32(static_cast<std::uint32_t>(motion.frames));
  w.U32(static_cast<std::uint32_t>(motion.channels));
  w.F64(motion.frame_time);
  w.F64s(motion.values);
  return w.Take();
}

Result<Motion> DecodeMotion(std::string_view blob) {
  ByteReader r(blob);
  const int version = r.U8();
  if (!r.ok()) return Corrupt("motion");
  if (version != kMotionCodecVersion) {
    return FailedPrecondition("motion blob has codec version " + std::to_string(version) +
                              ", this build reads version " + std::to_string(kMotionCodecVersion));
  }
  const int encoding = r.U8();
  if (encoding != kFloat64) return Corrupt("motion (unknown value encoding)");
  Motion m;
  const std::uint32_t frames = r.U32();
  const std::uint32_t channels = r.U32();
  m.frame_time = r.F64();
  if (!r.ok() || frames > 0x7fffffffu || channels > 0x7fffffffu) return Corrupt("motion");
  const std::uint64_t n = std::uint64_t{frames} * channels;
  if (n * sizeof(double) != r.remaining()) return Corrupt("motion (size mismatch)");
  m.frames = static_cast<int>(frames);
  m.channels = static_cast<int>(channels);
  r.F64s(static_cast<std::size_t>(n), m.values);
  if (!r.ok() || !r.AtEnd()) return Corrupt("motion");
  return m;
}

std::string EncodeHierarchy(const Skeleton& skeleton) {
  ByteWriter w;
  w.U8(kHierarchyCodecVersion);
  w.U32(static_cast<std::uint32_t>(skeleton.joints.size()));
  for (const Joint& j : skeleton.joints) {
    w.Str(j.name);
    w.I32(j.parent);
    for (double v : j.offset) w.F64(v);
    w.U8(static_cast<std::uint8_t>(j.channels.size()));
    for (ChannelType c : j.channels) w.U8(static_cast<std::uint8_t>(c));
    w.U32(static_cast<std::uint32_t>(j.end_sites.size()));
    for (const Vec3& e : j.end_sites) {
      for (double v : e) w.F64(v);
    }
  }
  return w.Take();
}

Result<Skeleton> DecodeHierarchy(std::string_view blob) {
  ByteReader r(blob);
  const int version = r.U8();
  if (!r.ok()) return Corrupt("hierarchy");
  if (version != kHierarchyCodecVersion) {
    return FailedPrecondition("hierarchy blob has codec version " + std::to_string(version) +
                              ", this build reads version " +
                              std::to_string(kHierarchyCodecVersion));
  }
  Skeleton s;
  const std::uint32_t count = r.Count(kMinJointBytes);
  if (!r.ok()) return Corrupt("hierarchy");
  s.joints.resize(count);
  int column = 0;
  for (std::uint32_t i = 0; i < count; ++i) {
    Joint& j = s.joints[i];
    j.name = r.Str();
    j.parent = r.I32();
    for (double& v : j.offset) v = r.F64();
    const int channels = r.U8();
    for (int c = 0; c < channels; ++c) {
      const int code = r.U8();
      if (code > static_cast<int>(ChannelType::kZrotation)) return Corrupt("hierarchy (channel)");
      j.channels.push_back(static_cast<ChannelType>(code));
    }
    const std::uint32_t ends = r.Count(24);
    j.end_sites.resize(ends);
    for (Vec3& e : j.end_sites) {
      for (double& v : e) v = r.F64();
    }
    if (!r.ok()) return Corrupt("hierarchy");
    if (j.parent < -1 || j.parent >= static_cast<int>(i)) return Corrupt("hierarchy (parent)");
    j.depth = j.parent < 0 ? 0 : s.joints[j.parent].depth + 1;
    j.first_channel = column;
    column += channels;
  }
  if (!r.AtEnd()) return Corrupt("hierarchy (trailing bytes)");
  s.channel_count = column;
  return s;
}

}  // namespace motiondb
