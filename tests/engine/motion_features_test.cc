// Motion features (engine/motion_features.h) on a hand-built skeleton whose numbers can be
// worked out by hand: layout, body height, travel, pose statistics, mirror invariance,
// smoothing, foot contact, stance duration, speed change; and sanity over every corpus file.
#include "engine/motion_features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/bvh_reader.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

constexpr ChannelType kRot[] = {ChannelType::kZrotation, ChannelType::kXrotation,
                                ChannelType::kYrotation};

void AddJoint(Skeleton& sk, const std::string& name, int parent, Vec3 offset, bool position,
              bool end_site = false) {
  Joint j;
  j.name = name;
  j.parent = parent;
  j.depth = parent < 0 ? 0 : sk.joints[parent].depth + 1;
  j.offset = offset;
  if (position) {
    j.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
  }
  j.channels.insert(j.channels.end(), std::begin(kRot), std::end(kRot));
  j.first_channel = sk.channel_count;
  sk.channel_count += static_cast<int>(j.channels.size());
  if (end_site) j.end_sites.push_back({0, 5, 0});
  sk.joints.push_back(std::move(j));
}

// Hips (6 channels) at height 23; spine and head 10 above each other; arms hanging from the
// spine at +-5 in x; legs 3 to the side then 10 + 10 down. Hips->head path 20, hips->foot 23:
// body height 43. Every other joint has Z X Y rotation channels, all zero.
Clip Figure(int frames, double frame_time) {
  Clip c;
  Skeleton& sk = c.skeleton;
  AddJoint(sk, "Hips", -1, {0, 23, 0}, true);
  AddJoint(sk, "Spine", 0, {0, 10, 0}, false);
  AddJoint(sk, "Head", 1, {0, 10, 0}, false, true);
  for (const char* side : {"Left", "Right"}) {
    const double x = std::string(side) == "Left" ? 5 : -5;
    const int spine = 1;
    AddJoint(sk, std::string(side) + "Arm", spine, {x, 8, 0}, false);
    AddJoint(sk, std::string(side) + "ForeArm", static_cast<int>(sk.joints.size()) - 1, {0, -6, 0},
             false);
    AddJoint(sk, std::string(side) + "Hand", static_cast<int>(sk.joints.size()) - 1, {0, -6, 0},
             false, true);
  }
  for (const char* side : {"Left", "Right"}) {
    const double x = std::string(side) == "Left" ? 3 : -3;
    AddJoint(sk, std::string(side) + "UpLeg", 0, {x, 0, 0}, false);
    AddJoint(sk, std::string(side) + "Leg", static_cast<int>(sk.joints.size()) - 1, {0, -10, 0},
             false);
    AddJoint(sk, std::string(side) + "Foot", static_cast<int>(sk.joints.size()) - 1, {0, -10, 0},
             false, true);
  }
  c.motion.frames = frames;
  c.motion.channels = sk.channel_count;
  c.motion.frame_time = frame_time;
  c.motion.values.assign(static_cast<std::size_t>(frames) * sk.channel_count, 0.0);
  for (int f = 0; f < frames; ++f) c.motion.at(f, 1) = 23;  // Hips Yposition
  return c;
}

MotionFeatures Features(const Clip& c) {
  return ComputeMotionFeatures(c, EnergyOptions{}, MapSkeleton(c.skeleton));
}

TEST(MotionFeaturesTest, Layout) {
  EXPECT_EQ(FlatFeatureSize(), 213);
  EXPECT_EQ(GroupOffset(FeatureGroup::kEnergy), 0);
  EXPECT_EQ(GroupOffset(FeatureGroup::kDistribution), 63);
  EXPECT_EQ(GroupOffset(FeatureGroup::kTravel), 126);
  EXPECT_EQ(GroupOffset(FeatureGroup::kPose), 129);
  EXPECT_EQ(GroupOffset(FeatureGroup::kTimeProfile), 164);
  EXPECT_EQ(GroupOffset(FeatureGroup::kContact), 204);
  EXPECT_EQ(GroupOffset(FeatureGroup::kStance), 207);
  EXPECT_STREQ(FeatureGroupName(FeatureGroup::kTimeProfile), "time_profile");
  EXPECT_EQ(GroupOffset(FeatureGroup::kTurn), 208);
  EXPECT_EQ(GroupOffset(FeatureGroup::kHeading), 209);
  EXPECT_EQ(GroupOffset(FeatureGroup::kStrokes), 211);
  EXPECT_STREQ(FeatureGroupName(FeatureGroup::kStance), "stance");
  EXPECT_STREQ(FeatureGroupName(FeatureGroup::kStrokes), "strokes");
  // A version-2 vector (203 values, another layout past the first 126): only the shared
  // energy and distribution prefix is read from it.
  const std::vector<double> v2(203, 1.0);
  EXPECT_EQ(GroupSpan(v2, FeatureGroup::kEnergy).size(), 63u);
  EXPECT_EQ(GroupSpan(v2, FeatureGroup::kDistribution).size(), 63u);
  for (FeatureGroup g : {FeatureGroup::kTravel, FeatureGroup::kPose, FeatureGroup::kTimeProfile,
                         FeatureGroup::kContact, FeatureGroup::kStance}) {
    EXPECT_TRUE(GroupSpan(v2, g).empty()) << FeatureGroupName(g);
  }
  // A version-3 vector (208 values): its seven groups are read, the three appended in
  // version 4 are empty.
  const std::vector<double> v3(kVersion3FlatSize, 1.0);
  EXPECT_EQ(GroupSpan(v3, FeatureGroup::kPose).size(), 35u);
  EXPECT_EQ(GroupSpan(v3, FeatureGroup::kStance).size(), 1u);
  for (FeatureGroup g : {FeatureGroup::kTurn, FeatureGroup::kHeading, FeatureGroup::kStrokes}) {
    EXPECT_TRUE(GroupSpan(v3, g).empty()) << FeatureGroupName(g);
  }
  const std::vector<double> flat(FlatFeatureSize(), 1.0);
  EXPECT_EQ(GroupSpan(flat, FeatureGroup::kPose).size(), 35u);
  EXPECT_TRUE(GroupSpan(std::vector<double>(63, 1.0), FeatureGroup::kPose).empty());
}

// Walking in x at 43 units (one body height) per second, nothing rotating: travel 1 and 1;
// the head 20/43 above the hips at radius 0; the hands 8 - 12 = -4 below the spine, i.e. 6/43
// above the hips at radius 5/43; no energy, so the energy groups are 0 and the time profile is
// unavailable.
TEST(MotionFeaturesTest, HandBuiltFigureWalking) {
  const double dt = 1.0 / 30;
  Clip c = Figure(31, dt);
  for (int f = 0; f < 31; ++f) c.motion.at(f, 0) = 43 * f * dt;
  const MotionFeatures m = Features(c);
  EXPECT_NEAR(m.body_height, 43, 1e-12);
  const auto travel = m.group(FeatureGroup::kTravel);
  EXPECT_NEAR(travel[0], 1.0, 1e-9);
  EXPECT_NEAR(travel[1], 1.0, 1e-9);
  const auto pose = m.group(FeatureGroup::kPose);
  EXPECT_NEAR(pose[0], 20.0 / 43, 1e-12);        // head height mean
  EXPECT_NEAR(pose[1], 0, 1e-9);                 // ... std
  EXPECT_NEAR(pose[4], 0, 1e-12);                // head radius mean
  EXPECT_NEAR(pose[7 + 0], 6.0 / 43, 1e-12);     // hand height mean
  EXPECT_NEAR(pose[7 + 4], 5.0 / 43, 1e-12);     // hand radius mean
  EXPECT_NEAR(pose[21 + 0], -20.0 / 43, 1e-12);  // foot height mean
  for (double x : m.group(FeatureGroup::kEnergy)) EXPECT_EQ(x, 0);
  EXPECT_NE(std::find(m.unavailable.begin(), m.unavailable.end(), FeatureGroup::kTimeProfile),
            m.unavailable.end());

  // The same walk sampled at 60 fps gives the same travel figures.
  Clip fast = Figure(61, dt / 2);
  for (int f = 0; f < 61; ++f) fast.motion.at(f, 0) = 43 * f * dt / 2;
  EXPECT_NEAR(Features(fast).group(FeatureGroup::kTravel)[0], 1.0, 1e-9);
  EXPECT_EQ(FlattenFeatures(m).size(), static_cast<std::size_t>(FlatFeatureSize()));
}

// Swinging the left arm or, identically, the right arm gives the same pose and time-profile
// features (the more active side comes first), while the per-joint energies differ by side.
TEST(MotionFeaturesTest, MirrorInvariantPoseAndTimeProfile) {
  auto swing = [](const std::string& arm) {
    Clip c = Figure(60, 1.0 / 30);
    const int j = c.skeleton.FindJoint(arm);
    const int xrot = c.skeleton.ChannelColumn(j, ChannelType::kXrotation);
    for (int f = 0; f < 60; ++f) c.motion.at(f, xrot) = 60 * std::sin(f * 0.2);
    return Features(c);
  };
  const MotionFeatures left = swing("LeftArm");
  const MotionFeatures right = swing("RightArm");
  for (FeatureGroup g : {FeatureGroup::kPose, FeatureGroup::kTimeProfile}) {
    const auto a = left.group(g), b = right.group(g);
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << i;
  }
  const auto a = left.group(FeatureGroup::kEnergy), b = right.group(FeatureGroup::kEnergy);
  EXPECT_NE(std::vector<double>(a.begin(), a.end()), std::vector<double>(b.begin(), b.end()));
  // The swinging arm's hand rises off its resting height: its max is above its min.
  EXPECT_GT(left.group(FeatureGroup::kPose)[7 + 2], left.group(FeatureGroup::kPose)[7 + 3]);
}

// Standing still: both feet down on every frame (duty 1, no flight, double support 1), no
// stance phase that begins and ends inside the clip (stance = the cap), no speed change.
TEST(MotionFeaturesTest, StandingFeetStayDown) {
  const MotionFeatures m = Features(Figure(20, 0.1));
  const auto contact = m.group(FeatureGroup::kContact);
  EXPECT_DOUBLE_EQ(contact[0], 1);
  EXPECT_DOUBLE_EQ(contact[1], 0);
  EXPECT_DOUBLE_EQ(contact[2], 1);
  EXPECT_DOUBLE_EQ(m.group(FeatureGroup::kStance)[0], kStanceCapSeconds);
  EXPECT_NEAR(m.group(FeatureGroup::kTravel)[2], 0, 1e-12);  // no speed change
}

// A hand-made gait at 10 fps (no smoothing: h = floor(0.05 / 0.1) = 0). Raising a leg by 60
// degrees about x lifts its foot from 3 to 13 (10/43 body heights, above kContactHeight); the
// frame it comes back down, the foot has moved 20 sin 60 = 17.3 units in z in 0.1 s (4 body
// heights/s, above kContactSpeed), so it is not yet in contact. Frames 0..13:
//   left leg raised on 2-3 and 8-9 (landing 4 and 10): down on 0 1, 5 6 7, 11 12 13;
//   right leg raised on 3-6 (landing 7):                down on 0 1 2, 8 .. 13.
// Down foot-frames 8 + 9 = 17 of 28; neither down on 3 and 4 (2 of 14); both on 0 1 11 12 13
// (5 of 14). The only stance phase inside the clip is the left foot's 5 6 7: 0.3 s.
TEST(MotionFeaturesTest, HandMadeGaitContactAndStance) {
  Clip c = Figure(14, 0.1);
  const int left =
      c.skeleton.ChannelColumn(c.skeleton.FindJoint("LeftUpLeg"), ChannelType::kXrotation);
  const int right =
      c.skeleton.ChannelColumn(c.skeleton.FindJoint("RightUpLeg"), ChannelType::kXrotation);
  for (int f : {2, 3, 8, 9}) c.motion.at(f, left) = 60;
  for (int f : {3, 4, 5, 6}) c.motion.at(f, right) = 60;
  const MotionFeatures m = Features(c);
  const auto contact = m.group(FeatureGroup::kContact);
  EXPECT_NEAR(contact[0], 17.0 / 28, 1e-12);
  EXPECT_NEAR(contact[1], 2.0 / 14, 1e-12);
  EXPECT_NEAR(contact[2], 5.0 / 14, 1e-12);
  EXPECT_NEAR(m.group(FeatureGroup::kStance)[0], 0.3, 1e-12);
  // Mirrored (the same legs' motion swapped), the group is the same.
  Clip mirrored = c.Copy();
  for (int f = 0; f < 14; ++f) {
    mirrored.motion.at(f, left) = c.motion.at(f, right);
    mirrored.motion.at(f, right) = c.motion.at(f, left);
  }
  const MotionFeatures w = Features(mirrored);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(w.group(FeatureGroup::kContact)[k], contact[k], 1e-12);
  EXPECT_NEAR(w.group(FeatureGroup::kStance)[0], 0.3, 1e-12);
}

// Travelling in x at 1, then 1.5, then 2 body heights per second, ten 0.1 s steps each: the
// last third is 1 body height/s faster than the first (kTravel[2] = kSpeedChangeWeight x 1);
// played backwards, 1 slower.
TEST(MotionFeaturesTest, SpeedChangeComparesLastAndFirstThird) {
  auto travel = [](bool backwards) {
    Clip c = Figure(31, 0.1);
    double x = 0;
    for (int step = 0; step < 30; ++step) {
      const int k = backwards ? 29 - step : step;
      const double speed = 43 * (k < 10 ? 1.0 : k < 20 ? 1.5 : 2.0);
      c.motion.at(step, 0) = x;
      x += speed * 0.1;
    }
    c.motion.at(30, 0) = x;
    return Features(c);
  };
  EXPECT_NEAR(travel(false).group(FeatureGroup::kTravel)[2], kSpeedChangeWeight, 1e-9);
  EXPECT_NEAR(travel(true).group(FeatureGroup::kTravel)[2], -kSpeedChangeWeight, 1e-9);
  EXPECT_NEAR(travel(false).group(FeatureGroup::kTravel)[0], 1.5, 1e-9);
}

// Moving averages: a linear ramp is unchanged (the window shrinks at the ends), a channel
// crossing +-180 is unwrapped before averaging, and h < 1 leaves the clip as it is.
TEST(MotionFeaturesTest, SmoothingUnwrapsAndKeepsRamps) {
  Clip c = Figure(5, 0.05);  // h = floor(0.05 / 0.05) = 1: three-frame average
  const int zrot = c.skeleton.ChannelColumn(1, ChannelType::kZrotation);
  const double angles[] = {170, 179, -172, -163, -154};  // steady +9 per frame through 180
  for (int f = 0; f < 5; ++f) {
    c.motion.at(f, 0) = 2.0 * f;
    c.motion.at(f, zrot) = angles[f];
  }
  const Clip s = SmoothForFeatures(c, 0.05);
  for (int f = 0; f < 5; ++f) EXPECT_NEAR(s.motion.at(f, 0), 2.0 * f, 1e-12);
  EXPECT_NEAR(s.motion.at(2, zrot), 188, 1e-12);  // (179 + 188 + 197) / 3, unwrapped
  EXPECT_NEAR(s.motion.at(0, zrot), 170, 1e-12);
  const Clip none = SmoothForFeatures(c, 0.01);
  EXPECT_EQ(none.motion.values, c.motion.values);
}

TEST(MotionFeaturesTest, EveryCorpusFileGivesFiniteFeatures) {
  MOTIONDB_REQUIRE_CORPUS();
  for (const auto& f : testing::CorpusFiles()) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f;
    const MotionFeatures m = Features(*clip);
    EXPECT_GT(m.body_height, 0) << f;
    for (double x : FlattenFeatures(m)) EXPECT_TRUE(std::isfinite(x)) << f;
  }
}

}  // namespace
}  // namespace motiondb
