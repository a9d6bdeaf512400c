#include "storage/motion_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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
  EXPECT_EQ(blob->size(), 2 + 4 + 4 + 8 + clip.motion.values.size() * 8);
  EXPECT_EQ((*blob)[0], kMotionCodecVersion);
  Result<Motion> back = DecodeMotion(*blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  Clip decoded;
  decoded.skeleton = clip.skeleton;
  decoded.motion = std::move(*back);
  ExpectSameClip(clip, decoded);
  EXPECT_TRUE(std::signbit(decoded.motion.values[0]));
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
