// Joint energy (docs/method.md §2) on a hand-made 2-joint clip whose energies are worked out on
// paper below, plus the edge cases the method fixes (no rotation channels, one frame, no End
// Site) and the range-of-motion table's parser.
#include "engine/energy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

// The clip of tests/data/energy/two_joint.bvh, built in code:
//   ROOT Hips  (6 channels: X/Y/Zposition, Zrotation Xrotation Yrotation), depth 0
//     JOINT Arm (3 channels: Zrotation Xrotation Yrotation), depth 1
//       End Site, depth 2                      => H = 2, w(Hips) = 2, w(Arm) = 1
//   4 frames, frame time 0.25 s                 => duration (N-1) dt = 0.75 s
//   frame  Hips(z x y)   Arm(z x y)
//   0      0  0 0        170   0  0
//   1      0 30 0       -170   0  0
//   2      0  0 0       -170   0 25
//   3      0  0 0       -170  15 25
Clip TwoJointClip() {
  Clip c;
  Joint hips;
  hips.name = "Hips";
  hips.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
                   ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
  Joint arm;
  arm.name = "Arm";
  arm.parent = 0;
  arm.depth = 1;
  arm.offset = {1, 0, 0};
  arm.channels = {ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
  arm.first_channel = 6;
  arm.end_sites = {{1, 0, 0}};
  c.skeleton.joints = {hips, arm};
  c.skeleton.channel_count = 9;
  c.motion.frames = 4;
  c.motion.channels = 9;
  c.motion.frame_time = 0.25;
  c.motion.values = {0, 0, 0, 0, 0,  0, 170,  0,  0,   //
                     1, 0, 0, 0, 30, 0, -170, 0,  0,   //
                     2, 0, 0, 0, 0,  0, -170, 0,  25,  //
                     3, 0, 0, 0, 0,  0, -170, 15, 25};
  return c;
}

constexpr double kTol = 1e-9;
const double kCos25 = std::cos(25.0 * std::numbers::pi / 180.0);
const double kSin25 = std::sin(25.0 * std::numbers::pi / 180.0);

EnergyOptions Options(EnergyMode m, EnergyNormalization n) {
  EnergyOptions o;
  o.mode = m;
  o.normalization = n;
  return o;
}

TEST(EnergyTest, WeightsCountEndSites) {
  const auto e = ComputeJointEnergies(TwoJointClip(), {});
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].depth, 0);
  EXPECT_EQ(e[0].weight, 2);
  EXPECT_EQ(e[1].depth, 1);
  EXPECT_EQ(e[1].weight, 1);
}

// rotvec. Hips: steps Rx(30), Rx(-30), identity => V = (60, 0, 0); E = 2 * 60/180 = 2/3.
// Arm: step 0->1 is Rz(170)^-1 Rz(-170) = Rz(-340) = Rz(20)             => (0, 0, 20)
//      step 1->2 is Ry(25)                                               => (0, 25, 0)
//      step 2->3 is Ry(-25) Rx(15) Ry(25): 15 degrees about Ry(-25) x = (cos25, 0, sin25)
//                                                                 => (15 cos25, 0, 15 sin25)
//      V = (15 cos25, 25, 20 + 15 sin25) = (13.5946, 25, 26.3393); E = 64.9339 / 180 = 0.360744
// (Euler would give 15 on x and 20 on z: rotvec sees the X step tilted by the Y rotation.)
TEST(EnergyTest, RotvecNone) {
  const auto e = ComputeJointEnergies(TwoJointClip(),
                                      Options(EnergyMode::kRotvec, EnergyNormalization::kNone));
  EXPECT_NEAR(e[0].energy, 2.0 * 60 / 180, kTol);
  EXPECT_NEAR(e[0].per_axis[0], 2.0 * 60 / 180, kTol);
  EXPECT_NEAR(e[0].per_axis[1], 0, kTol);
  EXPECT_NEAR(e[0].per_axis[2], 0, kTol);
  EXPECT_NEAR(e[1].per_axis[0], 15 * kCos25 / 180, kTol);
  EXPECT_NEAR(e[1].per_axis[1], 25.0 / 180, kTol);
  EXPECT_NEAR(e[1].per_axis[2], (20 + 15 * kSin25) / 180, kTol);
  EXPECT_NEAR(e[1].energy, (15 * kCos25 + 25 + 20 + 15 * kSin25) / 180, kTol);
  EXPECT_NEAR(e[1].energy, 0.3607438, 1e-6);
}

// Per second: divide by 0.75 s. Hips 0.888889, Arm 0.480992.
TEST(EnergyTest, RotvecPerSecondIsDefault) {
  const auto e = ComputeJointEnergies(TwoJointClip(), {});
  EXPECT_NEAR(e[0].energy, 2.0 * 60 / 180 / 0.75, kTol);
  EXPECT_NEAR(e[1].energy, (15 * kCos25 + 25 + 20 + 15 * kSin25) / 180 / 0.75, kTol);
  EXPECT_NEAR(e[1].energy, 0.4809918, 1e-6);
}

// euler. Hips X: |30| + |-30| + 0 = 60 => E = 2/3. Arm Z: wrap(-170 - 170) = wrap(-340) = 20
// (the wrap across 180), then 0, 0 => 20; Y: 0 + 25 + 0 = 25; X: 0 + 0 + 15 = 15.
// E(Arm) = (15 + 25 + 20) / 180 = 1/3; per second 4/9.
TEST(EnergyTest, EulerWrapsAcross180) {
  const auto none =
      ComputeJointEnergies(TwoJointClip(), Options(EnergyMode::kEuler, EnergyNormalization::kNone));
  EXPECT_NEAR(none[0].energy, 2.0 / 3, kTol);
  EXPECT_NEAR(none[1].per_axis[0], 15.0 / 180, kTol);
  EXPECT_NEAR(none[1].per_axis[1], 25.0 / 180, kTol);
  EXPECT_NEAR(none[1].per_axis[2], 20.0 / 180, kTol);
  EXPECT_NEAR(none[1].energy, 1.0 / 3, kTol);
  const auto ps = ComputeJointEnergies(
      TwoJointClip(), Options(EnergyMode::kEuler, EnergyNormalization::kPerSecond));
  EXPECT_NEAR(ps[0].energy, 2.0 / 3 / 0.75, kTol);
  EXPECT_NEAR(ps[1].energy, 4.0 / 9, kTol);
}

// paper: |A(N-1) - A(0)| per channel. Hips returns to 0 => E = 0. Arm Z |-170 - 170| = 340
// (no wrap), Y 25, X 15 => E = 380/180 = 2.111111; per second 2.814815.
TEST(EnergyTest, PaperIsNetDisplacement) {
  const auto none =
      ComputeJointEnergies(TwoJointClip(), Options(EnergyMode::kPaper, EnergyNormalization::kNone));
  EXPECT_NEAR(none[0].energy, 0, kTol);
  EXPECT_NEAR(none[1].per_axis[2], 340.0 / 180, kTol);
  EXPECT_NEAR(none[1].energy, 380.0 / 180, kTol);
  const auto ps = ComputeJointEnergies(
      TwoJointClip(), Options(EnergyMode::kPaper, EnergyNormalization::kPerSecond));
  EXPECT_NEAR(ps[0].energy, 0, kTol);
  EXPECT_NEAR(ps[1].energy, 380.0 / 180 / 0.75, kTol);
}

// Override: Arm z 90, Hips * 60. euler/none: Arm = 15/180 + 25/180 + 20/90 = 80/180;
// Hips = 2 * 60/60 = 2.
TEST(EnergyTest, RangeOfMotionOverride) {
  auto rom = RangeOfMotion::Parse("Arm z 90\nHips * 60\n");
  ASSERT_TRUE(rom.ok()) << rom.status().ToString();
  EnergyOptions o = Options(EnergyMode::kEuler, EnergyNormalization::kNone);
  o.range_of_motion = *rom;
  const auto e = ComputeJointEnergies(TwoJointClip(), o);
  EXPECT_NEAR(e[0].energy, 2.0, kTol);
  EXPECT_NEAR(e[1].per_axis[2], 20.0 / 90, kTol);
  EXPECT_NEAR(e[1].energy, 80.0 / 180, kTol);
  EXPECT_DOUBLE_EQ(rom->Get("Arm", 0), 180);
  EXPECT_DOUBLE_EQ(rom->Get("Arm", 2), 90);
  EXPECT_DOUBLE_EQ(rom->Get("Hips", 1), 60);
  EXPECT_DOUBLE_EQ(rom->Get("Nobody", 1), 180);
}

TEST(EnergyTest, RangeOfMotionFileFixture) {
  auto rom =
      RangeOfMotion::ReadFile((testing::TestDataDir() / "energy/two_joint_limits.txt").string());
  ASSERT_TRUE(rom.ok()) << rom.status().ToString();
  EXPECT_DOUBLE_EQ(rom->Get("Arm", 2), 90);
  EXPECT_DOUBLE_EQ(rom->Get("Hips", 0), 60);
  EXPECT_FALSE(RangeOfMotion::ReadFile("/nonexistent/limits.txt").ok());
}

struct BadRom {
  const char* text;
  int line;
  int column;
};

TEST(EnergyTest, RangeOfMotionRejectionsNameLineAndColumn) {
  const BadRom cases[] = {
      {"Arm", 1, 4},                    // axis missing
      {"Arm x", 1, 6},                  // degrees missing
      {"# c\n\nArm q 90", 3, 5},        // bad axis
      {"Arm x ninety", 1, 7},           // not a number
      {"Arm x 90deg", 1, 7},            // trailing junk in the number
      {"Arm x 0", 1, 7},                // must be > 0
      {"Arm x -5", 1, 7},               // must be > 0
      {"Arm x nan", 1, 7},              // not finite
      {"Arm x inf", 1, 7},              // not finite
      {"Arm x 90 extra", 1, 10},        // extra token
      {"Hips y 45\r\n  Arm  z", 2, 9},  // CRLF, indented, degrees missing
  };
  for (const BadRom& c : cases) {
    auto r = RangeOfMotion::Parse(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_EQ(r.status().where().line, c.line) << c.text << ": " << r.status().ToString();
    EXPECT_EQ(r.status().where().column, c.column) << c.text << ": " << r.status().ToString();
  }
  auto ok = RangeOfMotion::Parse("# only a comment\n\n  Arm X 1e2 # trailing comment\n");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_DOUBLE_EQ(ok->Get("Arm", 0), 100);
}

// The fixture file holds the same clip: reading it gives the same energies in every mode.
TEST(EnergyTest, FixtureFileMatchesClipBuiltInCode) {
  auto file = ReadBvhFile(testing::TestDataDir() / "energy/two_joint.bvh");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const Clip built = TwoJointClip();
  for (EnergyMode m : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
    for (EnergyNormalization n : {EnergyNormalization::kPerSecond, EnergyNormalization::kNone}) {
      const auto a = ComputeJointEnergies(*file, Options(m, n));
      const auto b = ComputeJointEnergies(built, Options(m, n));
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].weight, b[i].weight);
        EXPECT_NEAR(a[i].energy, b[i].energy, kTol);
      }
    }
  }
}

TEST(EnergyTest, OneFrameClipHasZeroEnergy) {
  Clip c = TwoJointClip();
  c.motion.frames = 1;
  c.motion.values.resize(9);
  for (EnergyMode m : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
    for (EnergyNormalization n : {EnergyNormalization::kPerSecond, EnergyNormalization::kNone}) {
      for (const JointEnergy& e : ComputeJointEnergies(c, Options(m, n))) {
        EXPECT_EQ(e.energy, 0.0);
      }
    }
  }
}

TEST(EnergyTest, JointWithoutRotationChannelsHasZeroEnergy) {
  Clip c = TwoJointClip();
  // Keep only Hips' position channels moving; drop its rotations from the layout.
  c.skeleton.joints[0].channels.resize(3);
  c.skeleton.joints[1].first_channel = 3;
  c.skeleton.channel_count = 6;
  std::vector<double> v;
  for (int f = 0; f < 4; ++f) {
    for (int k = 0; k < 9; ++k) {
      if (k < 3 || k >= 6) v.push_back(c.motion.values[f * 9 + k]);
    }
  }
  c.motion.channels = 6;
  c.motion.values = v;
  const auto e = ComputeJointEnergies(c, {});
  EXPECT_EQ(e[0].energy, 0.0);
  EXPECT_NEAR(e[1].energy, (15 * kCos25 + 25 + 20 + 15 * kSin25) / 180 / 0.75, kTol);
}

// No End Site anywhere: H = deepest joint depth, so that joint has weight 0 and energy 0.
TEST(EnergyTest, NoEndSiteGivesDeepestJointWeightZero) {
  Clip c = TwoJointClip();
  c.skeleton.joints[1].end_sites.clear();
  const auto e = ComputeJointEnergies(c, {});
  EXPECT_EQ(e[0].weight, 1);
  EXPECT_EQ(e[1].weight, 0);
  EXPECT_EQ(e[1].energy, 0.0);
  EXPECT_NEAR(e[0].energy, 60.0 / 180 / 0.75, kTol);
}

TEST(EnergyTest, ModeAndNormalizationNames) {
  for (EnergyMode m : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
    auto r = ParseEnergyMode(EnergyModeName(m));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(*r, m);
  }
  for (EnergyNormalization n : {EnergyNormalization::kPerSecond, EnergyNormalization::kNone}) {
    auto r = ParseNormalization(NormalizationName(n));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(*r, n);
  }
  EXPECT_FALSE(ParseEnergyMode("quat").ok());
  EXPECT_FALSE(ParseNormalization("per-frame").ok());
}

}  // namespace
}  // namespace motiondb
