// Compact binary codecs for a clip's motion samples and its hierarchy, as stored in the
// clip_motion and skeletons tables. Never the BVH text: a blend reads these, not a re-parse.
//
// Motion blob, little-endian:
//   u8  format version (kMotionCodecVersion = 1)
//   u8  value encoding (0 = IEEE-754 float64; the only one so far, exact round trip)
//   u32 frames, u32 channels, f64 frame_time, then frames * channels f64 values, row-major.
// Hierarchy blob, little-endian:
//   u8  format version (kHierarchyCodecVersion = 1)
//   u32 joint count, then per joint in file order:
//     str name (u32 length + bytes), i32 parent (-1 for a ROOT), 3 x f64 offset,
//     u8 channel count + one u8 per channel (ChannelType), u32 end-site count + 3 x f64 each.
//   depth, first_channel and channel_count are derived on decode, not stored.
// Decoding checks every length and invariant (parents before children, channel codes, sizes)
// and returns kInternal "corrupt ..." on any mismatch; a newer version is kFailedPrecondition.
#pragma once

#include <string>
#include <string_view>

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

inline constexpr int kMotionCodecVersion = 1;
inline constexpr int kHierarchyCodecVersion = 1;

// Requires motion.values.size() == frames * channels (checked: kInvalidArgument).
Result<std::string> EncodeMotion(const Motion& motion);
Result<Motion> DecodeMotion(std::string_view blob);

// Deterministic: equal skeletons give equal bytes, so the blob's hash identifies the hierarchy.
std::string EncodeHierarchy(const Skeleton& skeleton);
Result<Skeleton> DecodeHierarchy(std::string_view blob);

}  // namespace motiondb
