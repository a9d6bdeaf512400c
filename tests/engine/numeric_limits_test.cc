// The rule for numbers (engine/numeric_limits.h): what it refuses, where (the reader with
// LINE:COL, Analyze and Blend with the joint, channel and frame), and that clips at its very
// edges give finite signatures, distances, rankings and blends.
#include "engine/numeric_limits.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "engine/ranking.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

const char* kBase =
    "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.0333333\n"
    "0 90 0 0 0 0 1 2 3\n0 91 0 1 0 0 2 3 4\n";

Clip Base() {
  auto c = ReadBvh(kBase);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return std::move(c).value();
}

void ExpectAllFinite(const Signature& s, const std::string& what) {
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    EXPECT_TRUE(std::isfinite(s.joints[j].energy)) << what << " joint " << j;
    for (double v : s.joints[j].per_axis) EXPECT_TRUE(std::isfinite(v)) << what;
    EXPECT_TRUE(std::isfinite(s.grouping.limits[j].lower)) << what;
    EXPECT_TRUE(std::isfinite(s.grouping.limits[j].may_fall)) << what;
    // upper is +infinity only above the highest cluster, by definition (grouping.h).
    if (s.grouping.cluster_of_joint[j] != 0) {
      EXPECT_TRUE(std::isfinite(s.grouping.limits[j].upper)) << what;
    }
  }
  for (const Cluster& c : s.grouping.clusters) {
    EXPECT_TRUE(std::isfinite(c.energy) && std::isfinite(c.stddev)) << what;
  }
  for (std::size_t i = 0; i < s.features.size(); ++i) {
    ASSERT_TRUE(std::isfinite(s.features[i])) << what << " feature " << i;
  }
}

TEST(NumericLimitsTest, AcceptedRangesAreInclusive) {
  EXPECT_TRUE(IsAcceptedValue(kMaxAbsValue));
  EXPECT_TRUE(IsAcceptedValue(-kMaxAbsValue));
  EXPECT_TRUE(IsAcceptedValue(0));
  EXPECT_TRUE(IsAcceptedValue(-1e-320));  // tiny values are fine: nothing divides by them
  EXPECT_FALSE(IsAcceptedValue(std::nextafter(kMaxAbsValue, 2e9)));
  EXPECT_FALSE(IsAcceptedValue(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(IsAcceptedValue(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(IsAcceptedFrameTime(kMinFrameTime));
  EXPECT_TRUE(IsAcceptedFrameTime(kMaxFrameTime));
  EXPECT_FALSE(IsAcceptedFrameTime(1e-300));
  EXPECT_FALSE(IsAcceptedFrameTime(1e-320));
  EXPECT_FALSE(IsAcceptedFrameTime(0));
  EXPECT_FALSE(IsAcceptedFrameTime(std::numeric_limits<double>::quiet_NaN()));
}

TEST(NumericLimitsTest, ReaderAcceptsTheEdgesAndRefusesPastThem) {
  std::string edge = kBase;
  edge.replace(edge.find("0 90 0 0 0 0 1 2 3"), 18, "1e9 -1e9 1000000000 1e9 -1e9 1e-320 1 2 3");
  edge.replace(edge.find("0.0333333"), 9, "0.0001");
  auto ok = ReadBvh(edge);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->motion.at(0, 0), 1e9);

  std::string over = kBase;
  over.replace(over.find("0 91 0 1"), 8, "0 91 0 1.0000001e9");
  auto bad = ReadBvh(over);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().ToString(),
            "20:8: frame 1, channel 3: '1.0000001e9' is outside |value| <= 1e9");
}

TEST(NumericLimitsTest, ValidateClipNumbersNamesJointChannelAndFrame) {
  Clip c = Base();
  EXPECT_TRUE(ValidateClipNumbers(c).ok());
  c.motion.at(1, 7) = 1e160;  // Chest's Xrotation, frame 1
  Status s = ValidateClipNumbers(c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "the clip: joint 'Chest' channel Xrotation frame 1: 1e+160 is outside |value| <= 1e9");
  c.motion.at(1, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidateClipNumbers(c).message().find("channel Xrotation frame 1: nan"),
            std::string::npos);

  Clip o = Base();
  o.skeleton.joints[1].end_sites[0][2] = -3e9;
  EXPECT_EQ(ValidateClipNumbers(o).message(),
            "the clip: End Site 1 of joint 'Chest' OFFSET z -3e+09 is outside |value| <= 1e9");
  Clip t = Base();
  t.motion.frame_time = 1e-300;
  EXPECT_EQ(ValidateClipNumbers(t).message(),
            "the clip: frame time 1e-300 is outside 1e-4 .. 1e3 seconds");
}

// The check runs in SIMD lanes with a scalar tail: an offender anywhere in a long motion, of
// any kind, is found and named; the edges themselves pass.
TEST(NumericLimitsTest, ValidateClipNumbersFindsAnOffenderAnywhere) {
  Clip c = Base();
  const int frames = 29;  // 29 x 9 values: not a multiple of any lane count
  c.motion.values.resize(static_cast<std::size_t>(frames * c.motion.channels));
  for (std::size_t i = 0; i < c.motion.values.size(); ++i) {
    c.motion.values[i] = i % 2 ? kMaxAbsValue : -kMaxAbsValue;
  }
  c.motion.frames = frames;
  ASSERT_TRUE(ValidateClipNumbers(c).ok());
  const double bad[] = {std::nextafter(kMaxAbsValue, 2e9), -std::nextafter(kMaxAbsValue, 2e9),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::quiet_NaN()};
  for (std::size_t i = 0; i < c.motion.values.size(); ++i) {
    for (double v : bad) {
      const double was = c.motion.values[i];
      c.motion.values[i] = v;
      const Status s = ValidateClipNumbers(c);
      c.motion.values[i] = was;
      ASSERT_EQ(s.code(), StatusCode::kInvalidArgument) << "value " << i << " = " << v;
      const std::string frame = " frame " + std::to_string(i / 9) + ":";
      ASSERT_NE(s.message().find(frame), std::string::npos) << s.message();
    }
  }
}

TEST(NumericLimitsTest, AnalyzeRefusesAClipOutsideTheRule) {
  // A clip that did not come from the reader (a decoded row, a caller's own Clip).
  Clip c = Base();
  c.motion.at(0, 0) = 1e308;
  auto s = Analyze(c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("joint 'Hips' channel Xposition frame 0"), std::string::npos)
      << s.status().message();
}

// The worst a clip inside the rule can do: every value at +-1e9, the shortest frame time, and
// OFFSETs either at 1e9 or subnormal (a body height of ~1e-300 would divide lengths to inf).
Clip EdgeClip(const Clip& like, bool tiny_offsets) {
  Clip c = like.Copy();
  c.motion.frame_time = kMinFrameTime;
  for (std::size_t i = 0; i < c.motion.values.size(); ++i) {
    c.motion.values[i] = (i * 7919 % 3 == 0 ? -1 : 1) * kMaxAbsValue;
  }
  for (Joint& j : c.skeleton.joints) {
    for (double& v : j.offset) v = tiny_offsets ? 1e-300 : kMaxAbsValue;
    for (Vec3& e : j.end_sites) e = {tiny_offsets ? -1e-320 : -kMaxAbsValue, 0, 0};
    if (!tiny_offsets) continue;
    if (j.parent < 0) {
      // Frame 0 at the origin (at 1e9 a 1e-300 bone vanishes in rounding), later ones far away.
      for (std::size_t k = 0; k < j.channels.size(); ++k) {
        if (IsPosition(j.channels[k])) c.motion.at(0, j.first_channel + static_cast<int>(k)) = 0;
      }
      continue;
    }
    // The bones' position channels (Bandai has them on every joint) tiny too: the figure is
    // ~1e-300 tall while its root travels +-1e9.
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsPosition(j.channels[k])) continue;
      for (int f = 0; f < c.motion.frames; ++f) {
        c.motion.at(f, j.first_channel + static_cast<int>(k)) = 1e-300;
      }
    }
  }
  return c;
}

TEST(NumericLimitsTest, ClipsAtTheEdgesGiveFiniteSignaturesDistancesAndRankings) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_GE(files.size(), 6u);
  std::vector<Signature> library;
  for (std::size_t i = 0; i < 6; ++i) {
    auto clip = ReadBvhFile(files[i]);
    ASSERT_TRUE(clip.ok()) << clip.status().ToString();
    auto sig = Analyze(*clip);
    ASSERT_TRUE(sig.ok());
    library.push_back(std::move(sig).value());
    if (i == 0) {
      for (bool tiny : {false, true}) {
        const Clip edge = EdgeClip(*clip, tiny);
        for (EnergyMode mode : {EnergyMode::kRotvec, EnergyMode::kEuler, EnergyMode::kPaper}) {
          for (EnergyNormalization n :
               {EnergyNormalization::kPerSecond, EnergyNormalization::kNone}) {
            AnalysisOptions o;
            o.energy.mode = mode;
            o.energy.normalization = n;
            auto s = Analyze(edge, o);
            ASSERT_TRUE(s.ok()) << s.status().ToString();
            ExpectAllFinite(*s, std::string(EnergyModeName(mode)) + (tiny ? " tiny" : " huge"));
          }
        }
        auto s = Analyze(edge);
        ASSERT_TRUE(s.ok());
        library.push_back(std::move(s).value());
      }
    }
  }
  std::vector<std::vector<double>> features;
  for (const Signature& s : library) features.push_back(s.features);
  for (const Signature& a : library) {
    for (const Signature& b : library) {
      const double d = SignatureDistance(a, b);
      EXPECT_TRUE(std::isfinite(d) && d >= 0) << d;
    }
  }
  const RankingIndex index = RankingIndex::Build(features);
  for (std::size_t q = 0; q < library.size(); ++q) {
    const auto ranked = index.Rank(library[q].features, q);
    ASSERT_EQ(ranked.size(), library.size() - 1);
    for (std::size_t i = 0; i < ranked.size(); ++i) {
      EXPECT_TRUE(std::isfinite(ranked[i].distance)) << q << " " << i;
      if (i > 0) {
        EXPECT_LE(ranked[i - 1].distance, ranked[i].distance) << q << " " << i;
      }
    }
  }
}

TEST(NumericLimitsTest, RankSortsANanDistanceLastAndStaysAscending) {
  // Only a stored row from before the rule can hold NaN: the sort must stay a strict weak
  // order (std::sort with NaN compares is undefined) and put it last.
  std::vector<std::vector<double>> lib(8, std::vector<double>(FlatFeatureSize(), 0.0));
  for (std::size_t i = 0; i < lib.size(); ++i) {
    for (std::size_t k = 0; k < lib[i].size(); ++k)
      lib[i][k] = static_cast<double>((i + 1) * (k % 5));
  }
  lib[3][0] = std::numeric_limits<double>::quiet_NaN();
  for (int rerank : {0, 3}) {
    RankingOptions o;
    o.rerank_k = rerank;
    const RankingIndex index = RankingIndex::Build(lib, o);
    const auto ranked = index.Rank(lib[0], 0);
    ASSERT_EQ(ranked.size(), lib.size() - 1);
    EXPECT_EQ(ranked.back().index, 3u) << "rerank_k " << rerank;
    for (std::size_t i = 1; i + 1 < ranked.size(); ++i) {
      EXPECT_LE(ranked[i - 1].distance, ranked[i].distance);
      EXPECT_TRUE(std::isfinite(ranked[i].distance));
    }
  }
}

TEST(NumericLimitsTest, BlendRefusesAResultOutsideTheRuleAndItsOutputReadsBack) {
  // B's root stands at x = -9e8; aligned to A's root at x = +9e8 its later frames would move
  // past 1e9.
  Clip a = Base(), b = Base();
  std::string longer = kBase;
  longer.replace(longer.find("Frames: 2"), 9, "Frames: 4");
  longer += "0 92 0 2 0 0 3 4 5\n0 93 0 3 0 0 4 5 6\n";
  a = std::move(ReadBvh(longer)).value();
  b = a.Copy();
  for (int f = 0; f < a.motion.frames; ++f) a.motion.at(f, 0) = 9e8;
  for (int f = 0; f < b.motion.frames; ++f) b.motion.at(f, 0) = -9e8 + 1e8 * f;
  BlendOptions o;
  o.before = 1;
  o.after = 1;
  o.cut_a = 2;
  o.cut_b = 0;
  auto refused = Blend(a, b, o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("the blended clip: joint 'Hips' channel Xposition"),
            std::string::npos)
      << refused.status().message();
  // The plain cut moves B by the same alignment and is refused alike.
  auto cut_refused = PlainCut(a, b, o);
  ASSERT_FALSE(cut_refused.ok());
  EXPECT_EQ(cut_refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(cut_refused.status().message().find("the plain cut: joint 'Hips' channel Xposition"),
            std::string::npos)
      << cut_refused.status().message();

  o.align_root = false;  // the same clips unaligned stay inside the rule
  auto ok = Blend(a, b, o);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  auto reread = ReadBvh(WriteBvh(ok->clip));
  ASSERT_TRUE(reread.ok()) << reread.status().ToString();
  for (double v : reread->motion.values) EXPECT_TRUE(IsAcceptedValue(v));
  auto cut = PlainCut(a, b, o);
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  auto cut_reread = ReadBvh(WriteBvh(*cut));
  ASSERT_TRUE(cut_reread.ok()) << cut_reread.status().ToString();
  for (double v : cut_reread->motion.values) EXPECT_TRUE(IsAcceptedValue(v));
}

}  // namespace
}  // namespace motiondb
