// BVH writer: layout, number precision, column order, and reading back what was written.
#include "engine/bvh_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using C = ChannelType;

// Root "Hips" (3 positions, 3 rotations) with child "Chest" (ZXY) that has one End Site.
Clip SmallClip() {
  Clip clip;
  Joint hips;
  hips.name = "Hips";
  hips.offset = {1, 2, 3};
  hips.channels = {C::kXposition, C::kYposition, C::kZposition,
                   C::kZrotation, C::kXrotation, C::kYrotation};
  hips.end_sites = {{0, -1, 0}};
  Joint chest;
  chest.name = "Chest";
  chest.parent = 0;
  chest.depth = 1;
  chest.offset = {0, 5, 0};
  chest.channels = {C::kZrotation, C::kXrotation, C::kYrotation};
  chest.first_channel = 6;
  chest.end_sites = {{0, 4, 0}};
  clip.skeleton.joints = {hips, chest};
  clip.skeleton.channel_count = 9;
  clip.motion.frames = 2;
  clip.motion.channels = 9;
  clip.motion.frame_time = 1.0 / 120;
  clip.motion.values = {0, 90, 0, 0, 0, 0, 1, 2, 3, std::numbers::pi, -0.0, 1e-7, 1, 2, 3, 4, 5, 6};
  return clip;
}

TEST(BvhWriterTest, StandardLayoutWithTabsAndEndSitesAfterChildJoints) {
  const std::string text = WriteBvh(SmallClip(), {.significant_digits = 6});
  const std::string expected =
      "HIERARCHY\n"
      "ROOT Hips\n"
      "{\n"
      "\tOFFSET 1 2 3\n"
      "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "\tJOINT Chest\n"
      "\t{\n"
      "\t\tOFFSET 0 5 0\n"
      "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "\t\tEnd Site\n"
      "\t\t{\n"
      "\t\t\tOFFSET 0 4 0\n"
      "\t\t}\n"
      "\t}\n"
      "\tEnd Site\n"
      "\t{\n"
      "\t\tOFFSET 0 -1 0\n"
      "\t}\n"
      "}\n"
      "MOTION\n"
      "Frames: 2\n"
      "Frame Time: 0.008333333333333333\n"
      "0 90 0 0 0 0 1 2 3\n"
      "3.14159 -0 1e-07 1 2 3 4 5 6\n";
  EXPECT_EQ(text, expected);
}

TEST(BvhWriterTest, SignificantDigits) {
  Clip clip = SmallClip();
  clip.motion.values[0] = 2.0 / 3.0;
  auto first_value = [&](int digits) {
    const std::string text = WriteBvh(clip, {.significant_digits = digits});
    const auto row = text.find("Frame Time:");
    const auto start = text.find('\n', row) + 1;
    return text.substr(start, text.find(' ', start) - start);
  };
  EXPECT_EQ(first_value(6), "0.666667");
  EXPECT_EQ(first_value(9), "0.666666667");
  EXPECT_EQ(first_value(17), "0.6666666666666666");  // shortest that round-trips
  EXPECT_EQ(first_value(2), "0.666667");             // raised to the minimum of 6
  EXPECT_EQ(first_value(40), "0.6666666666666666");  // capped at 17
}

TEST(BvhWriterTest, ReadsBackExactlyAt17Digits) {
  const Clip clip = SmallClip();
  auto back = ReadBvh(WriteBvh(clip, {.significant_digits = 17}));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->motion.values, clip.motion.values);
  EXPECT_TRUE(std::signbit(back->motion.values[10]));
  EXPECT_EQ(back->motion.frame_time, clip.motion.frame_time);
  ASSERT_EQ(back->skeleton.joints.size(), 2u);
  for (int j = 0; j < 2; ++j) {
    const Joint& a = clip.skeleton.joints[j];
    const Joint& b = back->skeleton.joints[j];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.offset, b.offset);
    EXPECT_EQ(a.channels, b.channels);
    EXPECT_EQ(a.first_channel, b.first_channel);
    EXPECT_EQ(a.end_sites, b.end_sites);
  }
}

// A skeleton built in code whose joints are not in pre-order: the writer emits the hierarchy
// in pre-order and must move each joint's columns with it.
TEST(BvhWriterTest, NonPreorderJointsKeepTheirColumns) {
  Clip clip;
  Joint root{.name = "Root", .channels = {C::kYrotation}, .first_channel = 0, .end_sites = {}};
  Joint b{.name = "B",
          .parent = 0,
          .depth = 1,
          .channels = {C::kXrotation},
          .first_channel = 1,
          .end_sites = {}};
  Joint a_child{.name = "AChild",
                .parent = 3,
                .depth = 2,
                .channels = {C::kZrotation},
                .first_channel = 2,
                .end_sites = {}};
  Joint a{.name = "A",
          .parent = 0,
          .depth = 1,
          .channels = {C::kZposition},
          .first_channel = 3,
          .end_sites = {}};
  clip.skeleton.joints = {root, b, a_child, a};
  clip.skeleton.channel_count = 4;
  clip.motion = {.frames = 1, .channels = 4, .frame_time = 0.5, .values = {10, 11, 12, 13}};
  auto back = ReadBvh(WriteBvh(clip));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  const Skeleton& sk = back->skeleton;
  ASSERT_EQ(sk.joints.size(), 4u);
  // Written order: Root, B, A, AChild (children in index order, depth first).
  EXPECT_EQ(sk.joints[1].name, "B");
  EXPECT_EQ(sk.joints[2].name, "A");
  EXPECT_EQ(sk.joints[3].name, "AChild");
  EXPECT_EQ(sk.joints[3].parent, 2);
  for (const char* name : {"Root", "B", "A", "AChild"}) {
    const int old_j = clip.skeleton.FindJoint(name);
    const int new_j = sk.FindJoint(name);
    EXPECT_EQ(back->motion.at(0, sk.joints[new_j].first_channel),
              clip.motion.at(0, clip.skeleton.joints[old_j].first_channel))
        << name;
  }
}

TEST(BvhWriterTest, ForestAndChannelSubsetsRoundTrip) {
  for (const char* name : {"forest_two_roots.bvh", "channel_subsets.bvh", "rotation_orders.bvh",
                           "exponent_numbers.bvh"}) {
    SCOPED_TRACE(name);
    auto clip = ReadBvhFile(testing::TestDataDir() / "bvh" / name);
    ASSERT_TRUE(clip.ok()) << clip.status().ToString();
    const std::string once = WriteBvh(*clip, {.significant_digits = 17});
    auto back = ReadBvh(once);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->motion.values, clip->motion.values);
    EXPECT_EQ(back->skeleton.channel_count, clip->skeleton.channel_count);
    // Writing is a fixed point: what was read back writes the same text.
    EXPECT_EQ(WriteBvh(*back, {.significant_digits = 17}), once);
  }
}

TEST(BvhWriterTest, WriteFileAndReadItBack) {
  const auto dir = std::filesystem::temp_directory_path() / "motiondb_bvh_writer_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "small.bvh";
  ASSERT_TRUE(WriteBvhFile(SmallClip(), path).ok());
  auto back = ReadBvhFile(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->motion.frames, 2);
  std::filesystem::remove_all(dir);
  const Status s = WriteBvhFile(SmallClip(), dir / "missing" / "x.bvh");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace motiondb
