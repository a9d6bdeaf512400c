// Rhythm features (engine/rhythm_features.h): the stroke measure on hand-made paths (one
// out-and-back, n oscillations, jitter, up-only motion), and on the corpus: every Bandai wave of
// one hand has a larger measure on that hand than every raise of the same hand by the same
// style and take.
#include "engine/rhythm_features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "engine/bvh_reader.h"
#include "engine/motion_features.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

// n full oscillations of amplitude a along the left axis (k = 1) or the up axis (k = 2),
// sampled finely, starting and ending at 0.
std::vector<Vec3> Oscillation(int n, double a, int axis) {
  std::vector<Vec3> path;
  const int samples = 400;
  for (int i = 0; i <= samples; ++i) {
    Vec3 p{0, 0, 0};
    p[axis] = a * std::sin(2 * std::numbers::pi * n * i / samples);
    path.push_back(p);
  }
  return path;
}

TEST(RhythmFeaturesTest, StrokeMeasureCountsBackAndForth) {
  // Out and back once (half a sine, amplitude 0.3): strokes 1, log 1 = 0.
  std::vector<Vec3> once;
  for (int i = 0; i <= 100; ++i) once.push_back({0, 0.3 * std::sin(std::numbers::pi * i / 100), 0});
  EXPECT_NEAR(StrokeMeasure(once, 0), 0, 1e-9);
  // n full oscillations: the path is 4 n a, the range 2 a: strokes n.
  for (int n : {2, 5, 9}) EXPECT_NEAR(StrokeMeasure(Oscillation(n, 0.2, 1), 0), std::log(n), 1e-3);
  // Sampled every 1/15 s: at 1/60 s a frame every 4th point is read, which changes nothing for
  // a smooth path (n oscillations over 400 frames, 100 points read).
  EXPECT_NEAR(StrokeMeasure(Oscillation(5, 0.2, 1), 1.0 / 60), std::log(5), 0.02);
  // Up and down only: the up axis does not count (strokes floored at 0.5 on the other axes).
  EXPECT_NEAR(StrokeMeasure(Oscillation(5, 0.3, 2), 0), std::log(0.5), 1e-9);
  // Jitter of a still hand: the activity ramp keeps it near 0.
  EXPECT_LT(std::abs(StrokeMeasure(Oscillation(20, 0.001, 1), 0)), 0.05);
  // Fewer than 2 points.
  EXPECT_EQ(StrokeMeasure(std::span(once).first(1), 0), 0);
}

TEST(RhythmFeaturesTest, BandaiWavesHaveMoreStrokesThanRaises) {
  MOTIONDB_REQUIRE_CORPUS();
  // (hand, style_take) -> measure of that hand, for raises and waves.
  std::map<std::pair<int, std::string>, double> raise, wave;
  for (const auto& f : testing::CorpusFiles("labelled/bandai-namco-2-train")) {
    const std::string name = f.filename().string();
    for (int hand = 0; hand < 2; ++hand) {
      const std::string side = hand == 0 ? "left" : "right";
      const bool r = name.find("_raise-up-" + side + "-hand_") != std::string::npos;
      const bool w = name.find("_wave-" + side + "-hand_") != std::string::npos;
      if (!r && !w) continue;
      auto clip = ReadBvhFile(f);
      ASSERT_TRUE(clip.ok()) << f;
      auto s = Analyze(*clip);
      ASSERT_TRUE(s.ok()) << f;
      const double v = GroupSpan(s->features, FeatureGroup::kStrokes)[hand];
      const std::string key = name.substr(name.find("-hand_") + 6);
      (r ? raise : wave)[{hand, key}] = v;
    }
  }
  ASSERT_EQ(raise.size(), 28u);
  ASSERT_EQ(wave.size(), 28u);
  for (const auto& [key, v] : wave) {
    ASSERT_TRUE(raise.count(key)) << key.second;
    EXPECT_GT(v, raise.at(key)) << (key.first ? "right " : "left ") << key.second;
  }
}

}  // namespace
}  // namespace motiondb
