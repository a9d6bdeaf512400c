// Direction features (engine/direction_features.h): the facing frame, the signed net turn, the
// root's velocity and heading in the facing frame, on hand-made numbers; and on the corpus, the
// sign conventions (every Bandai walk-turn-left turns left, every walk-turn-right right) and a
// walk played backwards heading backwards.
#include "engine/direction_features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/bvh_reader.h"
#include "engine/motion_features.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

constexpr double kPi = std::numbers::pi;

// A facing whose forward is at `yaw` radians from +Z towards +X (the body's left when it faces
// +Z), i.e. turned left by `yaw`.
Facing Turned(double yaw) {
  Facing f;
  f.forward = {std::sin(yaw), 0, std::cos(yaw)};
  f.left = {std::cos(yaw), 0, -std::sin(yaw)};
  return f;
}

TEST(DirectionFeaturesTest, FacingFromLeftMinusRight) {
  // Left hip at +X, right at -X: the body faces +Z (forward = left x up).
  const auto f = FacingOf(std::pair{Vec3{1, 0, 0}, Vec3{-1, 0, 0}}, std::nullopt);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->left[0], 1, 1e-12);
  EXPECT_NEAR(f->forward[2], 1, 1e-12);
  EXPECT_NEAR(f->forward[0], 0, 1e-12);
  // Shoulders alone, and both pairs summed (vertical parts ignored).
  const auto s = FacingOf(std::nullopt, std::pair{Vec3{0, 5, -2}, Vec3{0, 4, 2}});
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->left[2], -1, 1e-12);
  EXPECT_NEAR(s->forward[0], 1, 1e-12);  // left -Z: facing +X
  EXPECT_FALSE(FacingOf(std::nullopt, std::nullopt).has_value());
  // No horizontal extent: no facing.
  EXPECT_FALSE(FacingOf(std::pair{Vec3{0, 1, 0}, Vec3{0, -1, 0}}, std::nullopt).has_value());
}

TEST(DirectionFeaturesTest, NetTurnIsSignedAndUnwrapped) {
  std::vector<Facing> quarter_left, quarter_right, full_left;
  for (int i = 0; i <= 10; ++i) {
    quarter_left.push_back(Turned(kPi / 2 * i / 10));
    quarter_right.push_back(Turned(-kPi / 2 * i / 10));
  }
  for (int i = 0; i <= 16; ++i) full_left.push_back(Turned(2 * kPi * i / 16));
  EXPECT_NEAR(NetTurnRadians(quarter_left), kPi / 2, 1e-12);
  EXPECT_NEAR(NetTurnRadians(quarter_right), -kPi / 2, 1e-12);
  EXPECT_NEAR(NetTurnRadians(full_left), 2 * kPi, 1e-12);  // not 0: frame by frame
  EXPECT_EQ(NetTurnRadians(std::span<const Facing>(quarter_left).first(1)), 0);
}

TEST(DirectionFeaturesTest, VelocityAndHeadingInTheFacingFrame) {
  // Facing +X (turned left by 90 degrees); root moves 2 units a frame along +X at 0.5 s a
  // frame, body height 4: forward 1 body height per second.
  const std::vector<Facing> f(3, Turned(kPi / 2));
  const std::vector<Vec3> forward = {{0, 0, 0}, {2, 0, 0}, {4, 0, 0}};
  const std::vector<Vec3> back = {{4, 0, 0}, {2, 0, 0}, {0, 0, 0}};
  const std::vector<Vec3> left = {{0, 0, 0}, {0, 0, -2}, {0, 0, -4}};  // the body's left is -Z
  auto v = BodyFrameVelocity(forward, f, 0.5, 4);
  EXPECT_NEAR(v[0], 1, 1e-12);
  EXPECT_NEAR(v[1], 0, 1e-12);
  v = BodyFrameVelocity(back, f, 0.5, 4);
  EXPECT_NEAR(v[0], -1, 1e-12);
  v = BodyFrameVelocity(left, f, 0.5, 4);
  EXPECT_NEAR(v[0], 0, 1e-12);
  EXPECT_NEAR(v[1], 1, 1e-12);
  // Heading: a unit vector above kHeadingSpeed, scaled down below it.
  auto h = HeadingDirection({-1, 0});
  EXPECT_NEAR(h[0], -1, 1e-12);
  h = HeadingDirection({0.1, 0});
  EXPECT_NEAR(h[0], 0.1 / kHeadingSpeed, 1e-12);
  EXPECT_EQ(HeadingDirection({0, 0})[0], 0);
  EXPECT_EQ(BodyFrameVelocity(std::span(forward).first(1), f, 0.5, 4)[0], 0);
  // A point 2 ahead and 1 up of the origin, body height 2: (1, 0, 0.5).
  const Vec3 p = ToBodyFrame({2, 1, 0}, {0, 0, 0}, Turned(kPi / 2), 2);
  EXPECT_NEAR(p[0], 1, 1e-12);
  EXPECT_NEAR(p[1], 0, 1e-12);
  EXPECT_NEAR(p[2], 0.5, 1e-12);
}

double Group(const Signature& s, FeatureGroup g, int k) { return GroupSpan(s.features, g)[k]; }

// Every walk-turn-left of the second Bandai session turns left by more than 45 degrees, every
// walk-turn-right right, and no plain walk turns by more than 45 degrees.
TEST(DirectionFeaturesTest, BandaiTurnsHaveTheirSign) {
  MOTIONDB_REQUIRE_CORPUS();
  int left = 0, right = 0, walks = 0;
  for (const auto& f : testing::CorpusFiles("labelled/bandai-namco-2-train")) {
    const std::string name = f.filename().string();
    const bool l = name.find("_walk-turn-left_") != std::string::npos;
    const bool r = name.find("_walk-turn-right_") != std::string::npos;
    const bool w = name.find("_walk_") != std::string::npos;
    if (!l && !r && !w) continue;
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f;
    auto s = Analyze(*clip);
    ASSERT_TRUE(s.ok()) << f;
    const double turn = Group(*s, FeatureGroup::kTurn, 0);
    if (l) {
      EXPECT_GT(turn, kPi / 4) << name;
      ++left;
    }
    if (r) {
      EXPECT_LT(turn, -kPi / 4) << name;
      ++right;
    }
    if (w) {
      EXPECT_LT(std::abs(turn), kPi / 4) << name;
      EXPECT_GT(Group(*s, FeatureGroup::kHeading, 0), 0.9) << name;  // forward
      ++walks;
    }
  }
  EXPECT_EQ(left, 14);
  EXPECT_EQ(right, 14);
  EXPECT_EQ(walks, 14);
}

// A walk played backwards walks backwards: its heading's forward part flips sign, while its
// turn flips too (the same path, the other way round).
TEST(DirectionFeaturesTest, ReversedWalkHeadsBackwards) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto dir = testing::CorpusDir();
  auto clip = ReadBvhFile(dir / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  ASSERT_TRUE(clip.ok());
  Clip reversed = clip->Copy();
  const Motion& m = clip->motion;
  for (int f = 0; f < m.frames; ++f) {
    const auto from = m.frame(m.frames - 1 - f);
    std::copy(from.begin(), from.end(), reversed.motion.frame(f).begin());
  }
  auto a = Analyze(*clip);
  auto b = Analyze(reversed);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(Group(*a, FeatureGroup::kHeading, 0), 0.9);
  EXPECT_LT(Group(*b, FeatureGroup::kHeading, 0), -0.9);
  EXPECT_NEAR(Group(*a, FeatureGroup::kTurn, 0), -Group(*b, FeatureGroup::kTurn, 0), 1e-9);
}

}  // namespace
}  // namespace motiondb
