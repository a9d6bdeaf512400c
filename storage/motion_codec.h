// Compact binary codecs for a clip's motion samples and its hierarchy, as stored in the
// clip_motion and skeletons tables. Never the BVH text: a blend reads these, not a re-parse.
//
// Motion blob, little-endian:
//   u8  format version (kMotionCodecVersion = 1)
//   u8  value encoding, both exact round trips of every double:
//       0 = IEEE-754 float64 (read, never written: libraries stored by older builds)
//       1 = XOR-packed (what EncodeMotion writes): each value's bits XOR the same channel's
//           one frame earlier (frame 0: XOR 0), stored without its high zero bytes
//   u32 frames, u32 channels, f64 frame_time, then
//   encoding 0: frames * channels f64 values, row-major;
//   encoding 1: ceil(n / 2) control bytes (value i's byte count 0..8 in the low nibble for
//               even i, the high nibble for odd i; an unused last nibble is 0), then each
//               value's count low-order bytes of its XOR, row-major (n = frames * channels).
//   A constant channel costs half a byte per frame instead of eight (about half of a Bandai
//   clip's values repeat the previous frame's). A build older than encoding 1 cannot read it.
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

// The largest motion blob EncodeMotion writes for n values: 18 header bytes, ceil(n / 2)
// control bytes, at most 8 bytes a value.
constexpr long long MaxEncodedMotionBytes(long long n) { return 18 + (n + 1) / 2 + 8 * n; }
// The largest value either backend stores in one column: SQLite's default SQLITE_MAX_LENGTH
// (1,000,000,000 bytes; PostgreSQL's bytea allows 1 GiB). A clip's source and its motion blob
// must each fit.
inline constexpr long long kMaxStoredValueBytes = 1'000'000'000;
// The most motion values (frames x channels) whose blob always fits: 117,647,056.
inline constexpr long long kMaxStoredMotionValues = (kMaxStoredValueBytes - 18 - 1) * 2 / 17;
static_assert(MaxEncodedMotionBytes(kMaxStoredMotionValues) <= kMaxStoredValueBytes);
static_assert(MaxEncodedMotionBytes(kMaxStoredMotionValues + 2) > kMaxStoredValueBytes);
inline constexpr int kHierarchyCodecVersion = 1;

// Requires motion.values.size() == frames * channels (checked: kInvalidArgument).
Result<std::string> EncodeMotion(const Motion& motion);
Result<Motion> DecodeMotion(std::string_view blob);

// Deterministic: equal skeletons give equal bytes, so the blob's hash identifies the hierarchy.
std::string EncodeHierarchy(const Skeleton& skeleton);
Result<Skeleton> DecodeHierarchy(std::string_view blob);

}  // namespace motiondb
