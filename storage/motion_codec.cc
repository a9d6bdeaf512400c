#include "storage/motion_codec.h"

#include <bit>
#include <cstring>

#include "storage/byte_io.h"

namespace motiondb {

namespace {
constexpr std::uint8_t kFloat64 = 0;
constexpr std::uint8_t kXorPacked = 1;
constexpr std::size_t kMotionHeaderBytes = 2 + 4 + 4 + 8;

void StoreLittle64(char* at, std::uint64_t v) {
  if constexpr (std::endian::native != std::endian::little) v = __builtin_bswap64(v);
  std::memcpy(at, &v, 8);
}
std::uint64_t LoadLittle64(const char* at) {
  std::uint64_t v;
  std::memcpy(&v, at, 8);
  if constexpr (std::endian::native != std::endian::little) v = __builtin_bswap64(v);
  return v;
}

// Value encoding 1: each value's IEEE-754 bits XOR the same channel's bits one frame earlier
// (frame 0: XOR 0), without its high zero bytes. A value equal to the previous frame's (a
// constant channel: half of a Bandai clip's) costs half a byte instead of eight; the round
// trip is bit-exact for every double, -0.0 and NaN payloads included.
void EncodeXorPacked(const std::vector<double>& values, std::size_t channels, std::string& out) {
  const std::size_t n = values.size();
  const std::size_t control_at = out.size();
  out.resize(control_at + (n + 1) / 2, '\0');
  std::size_t data_at = out.size();
  out.resize(data_at + n * 8 + 8);  // worst case, with slack for 8-byte stores
  char* data = out.data();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(values[i]);
    const std::uint64_t prev =
        i >= channels ? std::bit_cast<std::uint64_t>(values[i - channels]) : 0;
    const std::uint64_t x = bits ^ prev;
    const int bytes = x == 0 ? 0 : (64 - std::countl_zero(x) + 7) / 8;
    data[control_at + i / 2] |= static_cast<char>(bytes << (4 * (i % 2)));
    StoreLittle64(data + data_at, x);  // all 8 bytes; the next value overwrites the unused
    data_at += static_cast<std::size_t>(bytes);
  }
  out.resize(data_at);
}

// The inverse; false on any inconsistency (a count above 8, bytes left over or missing, a
// non-zero padding nibble).
bool DecodeXorPacked(std::string_view in, std::size_t n, std::size_t channels,
                     std::vector<double>& values) {
  const std::size_t control_bytes = (n + 1) / 2;
  if (in.size() < control_bytes) return false;
  if (n % 2 == 1 && (static_cast<std::uint8_t>(in[control_bytes - 1]) >> 4) != 0) return false;
  std::size_t total = 0;
  for (std::size_t c = 0; c < control_bytes; ++c) {
    const auto v = static_cast<std::uint8_t>(in[c]);
    if ((v & 15) > 8 || (v >> 4) > 8) return false;
    total += (v & 15) + (v >> 4);
  }
  if (total != in.size() - control_bytes) return false;
  values.resize(n);
  const char* data = in.data() + control_bytes;
  const std::size_t data_bytes = total;
  std::size_t at = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int bytes = (static_cast<std::uint8_t>(in[i / 2]) >> (4 * (i % 2))) & 15;
    std::uint64_t x = 0;
    if (at + 8 <= data_bytes) {
      x = bytes == 0 ? 0 : LoadLittle64(data + at) & (~std::uint64_t{0} >> (64 - 8 * bytes));
    } else {
      for (int b = 0; b < bytes; ++b) {
        x |= std::uint64_t{static_cast<std::uint8_t>(data[at + b])} << (8 * b);
      }
    }
    at += static_cast<std::size_t>(bytes);
    const std::uint64_t prev =
        i >= channels ? std::bit_cast<std::uint64_t>(values[i - channels]) : 0;
    values[i] = std::bit_cast<double>(x ^ prev);
  }
  return true;
}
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
  w.U8(kMotionCodecVersion);
  w.U8(kXorPacked);
  w.U32(static_cast<std::uint32_t>(motion.frames));
  w.U32(static_cast<std::uint32_t>(motion.channels));
  w.F64(motion.frame_time);
  EncodeXorPacked(motion.values, static_cast<std::size_t>(motion.channels), w.bytes());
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
  if (encoding != kFloat64 && encoding != kXorPacked) {
    return Corrupt("motion (unknown value encoding)");
  }
  Motion m;
  const std::uint32_t frames = r.U32();
  const std::uint32_t channels = r.U32();
  m.frame_time = r.F64();
  if (!r.ok() || frames > 0x7fffffffu || channels > 0x7fffffffu) return Corrupt("motion");
  const std::uint64_t n = std::uint64_t{frames} * channels;
  m.frames = static_cast<int>(frames);
  m.channels = static_cast<int>(channels);
  if (encoding == kXorPacked) {
    // At least half a byte per value: a huge declared count is refused before allocating.
    if (n > 2 * r.remaining() ||
        !DecodeXorPacked(blob.substr(kMotionHeaderBytes), static_cast<std::size_t>(n), channels,
                         m.values)) {
      return Corrupt("motion (packed values)");
    }
    return m;
  }
  if (n * sizeof(double) != r.remaining()) return Corrupt("motion (size mismatch)");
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
