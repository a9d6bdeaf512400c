#include "storage/motion_codec.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>

#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::ExpectSameClip;
using testing::MakeClip;

TEST(MotionCodecTest, RoundTripsValuesBitExactly) {
  Clip clip = MakeClip(5, 40, 7);
  // Values a text format would lose: -0, a denormal, the largest double, a 17-digit value.
  clip.motion.values[0] = -0.0;
  clip.motion.values[1] = std::numeric_limits<double>::denorm_min();
  clip.motion.values[2] = std::numeric_limits<double>::max();
  clip.motion.values[3] = 0.1 + 0.2;
  Result<std::string> blob = EncodeMotion(clip.motion);
  ASSERT_TRUE(blob.ok()) << blob.status().ToString();
  // Random values: half a control byte plus (almost always) eight bytes each, at most.
  EXPECT_LE(blob->size(),
            2 + 4 + 4 + 8 + clip.motion.values.size() * 8 + (clip.motion.values.size() + 1) / 2);
  EXPECT_EQ((*blob)[1], 1) << "value encoding 1 (XOR-packed)";
  EXPECT_EQ((*blob)[0], kMotionCodecVersion);
  Result<Motion> back = DecodeMotion(*blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  Clip decoded;
  decoded.skeleton = clip.skeleton;
  decoded.motion = std::move(*back);
  ExpectSameClip(clip, decoded);
  EXPECT_TRUE(std::signbit(decoded.motion.values[0]));
}

// Raw 64-bit patterns (NaN payloads, infinities, signed zeros, denormals), constant and
// changing channels: every bit comes back; constant channels cost half a byte per frame.
TEST(MotionCodecTest, PackedEncodingRoundTripsEveryBitPattern) {
  Motion m;
  m.frames = 50;
  m.channels = 7;
  m.frame_time = 1.0 / 30;
  std::mt19937_64 rng(11);
  const std::uint64_t specials[] = {0,
                                    0x8000000000000000ull,
                                    0x7ff0000000000000ull,
                                    0xfff0000000000000ull,
                                    0x7ff8000000000001ull,
                                    0x0000000000000001ull,
                                    0xffffffffffffffffull};
  for (int f = 0; f < m.frames; ++f) {
    for (int c = 0; c < m.channels; ++c) {
      std::uint64_t bits = 0;
      if (c == 0) bits = std::bit_cast<std::uint64_t>(12.5);  // constant
      if (c == 1) bits = specials[f % 7];
      if (c == 2) bits = rng();
      if (c == 3) bits = std::bit_cast<std::uint64_t>(f < 25 ? 1.0 : -90.25);  // a step
      if (c >= 4) bits = std::bit_cast<std::uint64_t>(std::sin(0.1 * f + c) * 180.0);
      m.values.push_back(std::bit_cast<double>(bits));
    }
  }
  Result<std::string> blob = EncodeMotion(m);
  ASSERT_TRUE(blob.ok());
  Result<Motion> back = DecodeMotion(*blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->values.size(), m.values.size());
  for (std::size_t i = 0; i < m.values.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back->values[i]),
              std::bit_cast<std::uint64_t>(m.values[i]))
        << i;
  }
  // One constant channel alone.
  Motion constant;
  constant.frames = 1000;
  constant.channels = 1;
  constant.values.assign(1000, 7.0);
  EXPECT_LE(EncodeMotion(constant)->size(), 2 + 4 + 4 + 8 + 8 + 500u);
}

// Blobs written before encoding 1 (value encoding 0: plain float64) still decode.
TEST(MotionCodecTest, ReadsTheFloat64EncodingOfEarlierBuilds) {
  const double values[] = {1.5, -0.0, 90.0, 1e-300, 3.25, 7.0};
  std::string blob;
  auto put = [&](std::uint64_t v, int bytes) {
    for (int b = 0; b < bytes; ++b) blob.push_back(static_cast<char>(v >> (8 * b)));
  };
  put(1, 1);  // version
  put(0, 1);  // value encoding 0
  put(2, 4);  // frames
  put(3, 4);  // channels
  put(std::bit_cast<std::uint64_t>(0.125), 8);
  for (double v : values) put(std::bit_cast<std::uint64_t>(v), 8);
  Result<Motion> m = DecodeMotion(blob);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->frames, 2);
  EXPECT_EQ(m->channels, 3);
  EXPECT_EQ(m->frame_time, 0.125);
  ASSERT_EQ(m->values.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(m->values[i]), std::bit_cast<std::uint64_t>(values[i]));
  }
}

TEST(MotionCodecTest, CorruptPackedControlsAreRejected) {
  const std::string blob = *EncodeMotion(MakeClip(2, 3, 1).motion);
  std::string bad = blob;
  bad[18] = '\x09';  // a byte count of 9
  EXPECT_EQ(DecodeMotion(bad).status().code(), StatusCode::kInternal);
  bad = blob;
  bad[1] = '\x02';  // an unknown value encoding
  EXPECT_EQ(DecodeMotion(bad).status().code(), StatusCode::kInternal);
}

TEST(MotionCodecTest, ZeroFramesRoundTrip) {
  Motion m;
  m.channels = 6;
  m.frame_time = 0.5;
  Result<std::string> blob = EncodeMotion(m);
  ASSERT_TRUE(blob.ok());
  Result<Motion> back = DecodeMotion(*blob);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->frames, 0);
  EXPECT_EQ(back->channels, 6);
  EXPECT_EQ(back->frame_time, 0.5);
}

TEST(MotionCodecTest, RejectsInconsistentMotion) {
  Motion m;
  m.frames = 2;
  m.channels = 3;
  m.values = {1, 2, 3};
  EXPECT_EQ(EncodeMotion(m).status().code(), StatusCode::kInvalidArgument);
}

TEST(MotionCodecTest, EveryTruncationIsRejected) {
  Clip clip = MakeClip(2, 3, 1);
  const std::string blob = *EncodeMotion(clip.motion);
  for (std::size_t n = 0; n < blob.size(); ++n) {
    Result<Motion> r = DecodeMotion(std::string_view(blob).substr(0, n));
    EXPECT_FALSE(r.ok()) << "prefix of " << n << " bytes accepted";
  }
  EXPECT_FALSE(DecodeMotion(blob + "x").ok()) << "trailing byte accepted";
}

TEST(MotionCodecTest, NewerVersionIsFailedPrecondition) {
  std::string blob = *EncodeMotion(MakeClip(2, 3, 1).motion);
  blob[0] = static_cast<char>(kMotionCodecVersion + 1);
  EXPECT_EQ(DecodeMotion(blob).status().code(), StatusCode::kFailedPrecondition);
}

TEST(MotionCodecTest, HugeDeclaredSizeDoesNotAllocate) {
  std::string blob = *EncodeMotion(MakeClip(2, 3, 1).motion);
  // frames = 0x7fffffff with the same short payload must be refused before allocating.
  blob[2] = blob[3] = blob[4] = '\xff';
  blob[5] = '\x7f';
  EXPECT_EQ(DecodeMotion(blob).status().code(), StatusCode::kInternal);
}

TEST(HierarchyCodecTest, RoundTripsAndDerivesLayout) {
  Clip clip = MakeClip(6, 1, 3, "mixamorig:Hips-");
  // A forest: a second ROOT with only rotations and two End Sites.
  Joint extra;
  extra.name = "Prop.1";
  extra.parent = -1;
  extra.offset = {1, 2, 3};
  extra.channels = {ChannelType::kYrotation};
  extra.first_channel = clip.skeleton.channel_count;
  extra.end_sites = {{1, 0, 0}, {0, -0.0, 2}};
  clip.skeleton.joints.push_back(extra);
  clip.skeleton.channel_count += 1;
  const std::string blob = EncodeHierarchy(clip.skeleton);
  EXPECT_EQ(blob, EncodeHierarchy(clip.skeleton)) << "encoding must be deterministic";
  Result<Skeleton> back = DecodeHierarchy(blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  Clip decoded;
  decoded.skeleton = std::move(*back);
  decoded.motion = clip.motion;
  ExpectSameClip(clip, decoded);
}

TEST(HierarchyCodecTest, RejectsCorruption) {
  const Skeleton s = MakeClip(3, 1, 3).skeleton;
  const std::string blob = EncodeHierarchy(s);
  for (std::size_t n = 0; n < blob.size(); ++n) {
    EXPECT_FALSE(DecodeHierarchy(std::string_view(blob).substr(0, n)).ok()) << n;
  }
  EXPECT_FALSE(DecodeHierarchy(blob + '\0').ok());
  // A parent that comes after its child.
  Skeleton bad = s;
  bad.joints[1].parent = 2;
  EXPECT_EQ(DecodeHierarchy(EncodeHierarchy(bad)).status().code(), StatusCode::kInternal);
  // A channel code out of range.
  Skeleton bad_channel = s;
  bad_channel.joints[0].channels[0] = static_cast<ChannelType>(9);
  EXPECT_EQ(DecodeHierarchy(EncodeHierarchy(bad_channel)).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace motiondb
