// Tests engine/auto_cut: the cut pair motion graphs would choose, in the body's own frame.
#include "engine/auto_cut.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "engine/bvh_reader.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using CT = ChannelType;
constexpr double kDt = 1.0 / 30;

// Root (6 channels), Hips (6 channels), Spine and Arm (3 rotations each), End Sites.
Skeleton FourJointSkeleton() {
  const std::vector<CT> six = {CT::kXposition, CT::kYposition, CT::kZposition,
                               CT::kZrotation, CT::kXrotation, CT::kYrotation};
  const std::vector<CT> three = {CT::kZrotation, CT::kXrotation, CT::kYrotation};
  Skeleton s;
  s.joints.resize(4);
  s.joints[0].name = "Root";
  s.joints[0].channels = six;
  s.joints[1] = {"Hips", 0, 1, {0, 90, 0}, six, 6, {}};
  s.joints[2] = {"Spine", 1, 2, {0, 20, 0}, three, 12, {{0, 10, 0}}};
  s.joints[3] = {"Arm", 2, 3, {15, 0, 0}, three, 15, {{20, 0, 0}}};
  s.channel_count = 18;
  return s;
}

// A walk-like motion of `frames` frames: Hips moving forward along z and swaying, the spine
// and arm swinging with phase `phase`.
Clip MakeClip(int frames, double phase, double speed = 1.0) {
  const Skeleton s = FourJointSkeleton();
  Clip c;
  c.skeleton = s;
  c.motion.frames = frames;
  c.motion.channels = s.channel_count;
  c.motion.frame_time = kDt;
  c.motion.values.assign(static_cast<std::size_t>(frames) * s.channel_count, 0.0);
  for (int f = 0; f < frames; ++f) {
    const double t = speed * 0.2 * f + phase;
    c.motion.at(f, 6) = 2 * std::sin(t);           // Hips x sway
    c.motion.at(f, 7) = 90 + 3 * std::cos(2 * t);  // Hips height
    c.motion.at(f, 8) = 1.5 * f * speed;           // Hips forward
    c.motion.at(f, 11) = 10 * std::sin(t);         // Hips yaw
    c.motion.at(f, 12) = 15 * std::sin(t + 1);     // Spine
    c.motion.at(f, 13) = 5 * std::cos(t);
    c.motion.at(f, 15) = 40 * std::sin(t + 2);  // Arm
    c.motion.at(f, 16) = 20 * std::cos(t);
  }
  return c;
}

// The clip from frame `first` on, turned by `yaw` degrees about Y and moved on the floor by
// (dx, dz) through its constant Root joint: the same motion elsewhere, facing elsewhere.
Clip Moved(const Clip& in, int first, double yaw, double dx, double dz) {
  Clip c = in.Copy();
  c.motion.frames = in.motion.frames - first;
  c.motion.values.assign(
      in.motion.values.begin() + static_cast<std::ptrdiff_t>(first) * in.motion.channels,
      in.motion.values.end());
  const int root_x = c.skeleton.ChannelColumn(0, CT::kXposition);
  const int root_z = c.skeleton.ChannelColumn(0, CT::kZposition);
  const int root_yaw = c.skeleton.ChannelColumn(0, CT::kYrotation);
  for (int f = 0; f < c.motion.frames; ++f) {
    c.motion.at(f, root_x) += dx;
    c.motion.at(f, root_z) += dz;
    c.motion.at(f, root_yaw) += yaw;
  }
  return c;
}

TEST(AutoCutTest, FindsTheSameMotionTurnedAndMovedOnTheFloor) {
  const Clip a = MakeClip(150, 0.0);
  const Clip b = Moved(a, 40, 90, 500, -300);
  AutoCutOptions o;
  o.before = 10;
  o.after = 10;
  auto r = ChooseCut(a, b, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_LT(r->cost, 1e-6);
  EXPECT_EQ(r->cut_b, r->cut_a - 40);
  // A pair elsewhere costs more.
  auto other = CutCost(a, b, 80, 3, o);
  ASSERT_TRUE(other.ok());
  EXPECT_GT(*other, 1.0);
}

TEST(AutoCutTest, ChoosesTheCheapestPairOfTheRanges) {
  const Clip a = MakeClip(90, 0.0);
  const Clip b = MakeClip(70, 1.3, 1.4);
  AutoCutOptions o;
  o.before = 5;
  o.after = 5;
  o.range_a = {30, 80};
  o.range_b = {0, 40};
  auto r = ChooseCut(a, b, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GE(r->cut_a, 30);
  EXPECT_LE(r->cut_a, 80);
  EXPECT_GE(r->cut_b, 0);
  EXPECT_LE(r->cut_b, 40);
  // Short ranges are searched exhaustively: no pair of them is cheaper.
  double best = 1e300;
  for (int i = 30; i <= 80; ++i) {
    for (int j = 0; j <= 40; ++j) best = std::min(best, *CutCost(a, b, i, j, o));
  }
  EXPECT_DOUBLE_EQ(r->cost, best);
  EXPECT_DOUBLE_EQ(*CutCost(a, b, r->cut_a, r->cut_b, o), r->cost);
  EXPECT_EQ(r->compared, 51 * 41);
}

TEST(AutoCutTest, LongClipsAreSearchedCoarseToFine) {
  // 10,000 frames each: ~2 x 10^4 pair distances, not 10^8, and no worse than random pairs.
  const Clip a = MakeClip(10000, 0.0);
  const Clip b = MakeClip(10000, 2.1, 1.3);
  AutoCutOptions o;
  auto r = ChooseCut(a, b, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_LT(r->compared, 30000);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> fa(o.before, 9999), fb(0, 9999 - o.after);
  for (int k = 0; k < 200; ++k) {
    const int i = fa(rng), j = fb(rng);
    EXPECT_LE(r->cost, *CutCost(a, b, i, j, o) + 1e-12) << i << " " << j;
  }
}

TEST(AutoCutTest, InvalidOptionsAreRefused) {
  const Clip a = MakeClip(60, 0.0);
  const Clip b = MakeClip(50, 1.0);
  struct Case {
    const char* what;
    std::function<void(AutoCutOptions&)> change;
    StatusCode code;
    const char* message;
  };
  const Case cases[] = {
      {"before", [](AutoCutOptions& o) { o.before = 0; }, StatusCode::kInvalidArgument,
       "before must be >= 1"},
      {"after", [](AutoCutOptions& o) { o.after = 0; }, StatusCode::kInvalidArgument,
       "after must be >= 1"},
      {"window low", [](AutoCutOptions& o) { o.window = -1; }, StatusCode::kInvalidArgument,
       "auto-cut window must be in [0, 30]"},
      {"window high", [](AutoCutOptions& o) { o.window = 31; }, StatusCode::kInvalidArgument,
       "auto-cut window must be in [0, 30]"},
      {"up axis", [](AutoCutOptions& o) { o.up_axis = 3; }, StatusCode::kInvalidArgument,
       "up_axis"},
      {"range a below",
       [](AutoCutOptions& o) {
         o.range_a = {5, 20};
       },
       StatusCode::kInvalidArgument, "cut_a range [5, 20] must lie within [10, 59]"},
      {"range a above",
       [](AutoCutOptions& o) {
         o.range_a = {20, 60};
       },
       StatusCode::kInvalidArgument, "cut_a range [20, 60] must lie within [10, 59]"},
      {"range b above",
       [](AutoCutOptions& o) {
         o.range_b = {0, 40};
       },
       StatusCode::kInvalidArgument, "cut_b range [0, 40] must lie within [0, 39]"},
      {"range empty",
       [](AutoCutOptions& o) {
         o.range_b = {9, 3};
       },
       StatusCode::kInvalidArgument, "cut_b range [9, 3]"},
      {"window longer than B", [](AutoCutOptions& o) { o.after = 50; },
       StatusCode::kInvalidArgument, "clip B is too short for the blend window"},
  };
  for (const Case& c : cases) {
    AutoCutOptions o;
    c.change(o);
    auto r = ChooseCut(a, b, o);
    ASSERT_FALSE(r.ok()) << c.what;
    EXPECT_EQ(r.status().code(), c.code) << c.what;
    EXPECT_NE(r.status().message().find(c.message), std::string::npos)
        << c.what << ": " << r.status().message();
  }
  // Clips of other rigs cannot be blended at all.
  Clip other = b.Copy();
  other.skeleton.joints[3].name = "Hand";
  auto r = ChooseCut(a, other, AutoCutOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("'Arm' vs 'Hand'"), std::string::npos);
}

TEST(AutoCutCorpusTest, WalkToRunOfOneRigFindsACheaperCutThanAFixedOne) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto dir = testing::CorpusDir() / "labelled/bandai-namco-1";
  auto walk = ReadBvhFile(dir / "dataset-1_walk_normal_001.bvh");
  auto run = ReadBvhFile(dir / "dataset-1_run_normal_001.bvh");
  ASSERT_TRUE(walk.ok() && run.ok());
  AutoCutOptions o;
  auto r = ChooseCut(*walk, *run, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto fixed = CutCost(*walk, *run, 100, 5, o);  // run_normal has 24 frames
  ASSERT_TRUE(fixed.ok());
  EXPECT_LT(r->cost, *fixed);
  EXPECT_GT(r->cost, 0);
}

}  // namespace
}  // namespace motiondb
