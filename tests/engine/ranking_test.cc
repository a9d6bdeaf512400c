// The ranking distance (engine/ranking.h): group metrics, fusion and library scales, the index's
// contract (self left out, ascending, fused-nearest first), near duplicates of every Bandai clip
// found at rank 1, and the CMU 01_01 pair across rigs found at rank 1 among the whole corpus.
#include "engine/ranking.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "engine/bvh_reader.h"
#include "engine/rotation.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;

std::vector<double> Flat(double fill) { return std::vector<double>(FlatFeatureSize(), fill); }

TEST(RankingTest, GroupDistanceIsL1ForEnergyAndEuclideanElsewhere) {
  std::vector<double> a = Flat(0), b = Flat(0);
  const int e = GroupOffset(FeatureGroup::kEnergy);
  a[e] = 1, a[e + 1] = 2;  // energy: |1| + |2| = 3
  const int p = GroupOffset(FeatureGroup::kPose);
  b[p] = 3, b[p + 1] = 4;  // pose: sqrt(9 + 16) = 5
  EXPECT_DOUBLE_EQ(GroupDistance(a, b, FeatureGroup::kEnergy), 3);
  EXPECT_DOUBLE_EQ(GroupDistance(a, b, FeatureGroup::kPose), 5);
  EXPECT_DOUBLE_EQ(GroupDistance(a, b, FeatureGroup::kTravel), 0);
  EXPECT_DOUBLE_EQ(GroupDistance(b, a, FeatureGroup::kPose), 5);
  RankingScales s;
  s.group = {3, 1, 1, 10, 1, 1, 1, 1, 1, 1};
  const double we = kGroupWeights[static_cast<int>(FeatureGroup::kEnergy)];
  const double wp = kGroupWeights[static_cast<int>(FeatureGroup::kPose)];
  EXPECT_DOUBLE_EQ(FusedDistance(a, b, s), we * 3.0 / 3 + wp * 5.0 / 10);
  EXPECT_DOUBLE_EQ(FusedDistance(a, a, s), 0);
  // A vector in the version-1 layout (63 energies only): the groups it lacks count 0, nothing
  // is read past it; its energy group is compared (63 * |1 - 0| / 3).
  const std::vector<double> short_v(63, 1.0);
  EXPECT_DOUBLE_EQ(GroupDistance(short_v, b, FeatureGroup::kPose), 0);
  EXPECT_DOUBLE_EQ(FusedDistance(short_v, b, s), we * 63.0 / 3);
}

TEST(RankingTest, LibraryScalesAreMediansOfPairDistances) {
  // Three entries differing only in travel[0]: 0, 1, 3 -> pair distances 1, 3, 2 -> median 2.
  std::vector<std::vector<double>> lib(3, Flat(0));
  const int t = GroupOffset(FeatureGroup::kTravel);
  lib[1][t] = 1;
  lib[2][t] = 3;
  const RankingScales s = LibraryScales(lib);
  EXPECT_DOUBLE_EQ(s.group[static_cast<int>(FeatureGroup::kTravel)], 2);
  // Groups with no spread get scale 1, not 0 (no division by zero).
  EXPECT_DOUBLE_EQ(s.group[static_cast<int>(FeatureGroup::kEnergy)], 1);
  // Fewer than two entries: the documented defaults.
  EXPECT_EQ(LibraryScales(std::span(lib).first(1)).group, DefaultRankingScales().group);
}

TEST(RankingTest, RankLeavesSelfOutAndSortsAscending) {
  std::vector<std::vector<double>> lib;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 30; ++i) {
    std::vector<double> f = Flat(0);
    for (double& x : f) x = u(rng);
    lib.push_back(std::move(f));
  }
  for (int k : {0, 5}) {
    RankingOptions o;
    o.rerank_k = k;
    const RankingIndex index = RankingIndex::Build(lib, o);
    ASSERT_EQ(index.size(), lib.size());
    const auto r = index.Rank(lib[4], 4);
    ASSERT_EQ(r.size(), lib.size() - 1);
    EXPECT_TRUE(
        std::none_of(r.begin(), r.end(), [](const RankedEntry& e) { return e.index == 4; }));
    for (std::size_t i = 1; i < r.size(); ++i) EXPECT_LE(r[i - 1].distance, r[i].distance);
    // The entry nearest by the fused distance is first, with or without re-ranking.
    const auto nearest = std::min_element(
        r.begin(), r.end(), [](const auto& a, const auto& b) { return a.fused < b.fused; });
    EXPECT_EQ(r.front().index, nearest->index);
    // Without self, the query's own entry is first at distance 0.
    const auto all = index.Rank(lib[4]);
    ASSERT_EQ(all.size(), lib.size());
    EXPECT_EQ(all.front().index, 4u);
    EXPECT_EQ(all.front().fused, 0);
  }
}

// Analyzes a file; the test fails (and returns an empty signature) when it cannot.
Signature AnalyzeFile(const fs::path& f) {
  auto clip = ReadBvhFile(f);
  EXPECT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
  if (!clip.ok()) return {};
  auto s = Analyze(*clip);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(s).value() : Signature{};
}

std::vector<std::vector<double>> FeaturesOf(const std::vector<Signature>& sigs) {
  std::vector<std::vector<double>> out;
  for (const Signature& s : sigs) out.push_back(s.features);
  return out;
}

// The pinned defaults are the Bandai medians: if the features change, this says by how much.
TEST(RankingTest, LibraryScalesOfBandaiMatchDefaults) {
  MOTIONDB_REQUIRE_CORPUS();
  std::vector<Signature> sigs;
  for (const auto& f : testing::CorpusFiles("labelled/bandai-namco-1")) {
    sigs.push_back(AnalyzeFile(f));
  }
  ASSERT_EQ(sigs.size(), 90u);
  const RankingScales s = LibraryScales(FeaturesOf(sigs));
  const RankingScales d = DefaultRankingScales();
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    std::printf("scale %-13s %.6g\n", FeatureGroupName(static_cast<FeatureGroup>(g)), s.group[g]);
    EXPECT_NEAR(s.group[g], d.group[g], 1e-3 * d.group[g]) << g;
  }
}

ChannelType ColumnType(const Skeleton& sk, int column) {
  for (const Joint& j : sk.joints) {
    const int k = column - j.first_channel;
    if (k >= 0 && k < static_cast<int>(j.channels.size())) return j.channels[k];
  }
  return ChannelType::kXposition;
}

// The clip at a new frame time, channels interpolated linearly (rotation steps wrapped into
// (-180, 180], so a channel crossing +-180 does not sweep through 0).
Clip Resample(const Clip& c, double frame_time) {
  Clip d = c.Copy();
  const Motion& m = c.motion;
  const int frames = static_cast<int>(m.DurationSeconds() / frame_time + 1e-9) + 1;
  d.motion.frames = frames;
  d.motion.frame_time = frame_time;
  d.motion.values.assign(static_cast<std::size_t>(frames) * m.channels, 0);
  for (int f = 0; f < frames; ++f) {
    const double t = f * frame_time / m.frame_time;
    const int f0 = std::min(static_cast<int>(t), m.frames - 1);
    const int f1 = std::min(f0 + 1, m.frames - 1);
    const double w = t - f0;
    for (int ch = 0; ch < m.channels; ++ch) {
      double step = m.at(f1, ch) - m.at(f0, ch);
      if (IsRotation(ColumnType(c.skeleton, ch))) step = WrapDegrees(step);
      d.motion.at(f, ch) = m.at(f0, ch) + w * step;
    }
  }
  return d;
}

Clip Trim(const Clip& c, double fraction) {
  Clip d = c.Copy();
  const int cut = static_cast<int>(c.motion.frames * fraction);
  d.motion.frames = c.motion.frames - 2 * cut;
  const auto row = static_cast<std::ptrdiff_t>(c.motion.channels);
  d.motion.values.assign(c.motion.values.begin() + cut * row,
                         c.motion.values.begin() + (c.motion.frames - cut) * row);
  return d;
}

Clip AddRotationNoise(const Clip& c, double stddev_degrees, std::mt19937& rng) {
  Clip d = c.Copy();
  std::normal_distribution<double> noise(0, stddev_degrees);
  for (const Joint& j : d.skeleton.joints) {
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsRotation(j.channels[k])) continue;
      for (int f = 0; f < d.motion.frames; ++f) {
        d.motion.at(f, j.first_channel + static_cast<int>(k)) += noise(rng);
      }
    }
  }
  return d;
}

// Each of the 90 Bandai clips, changed three ways, is queried against the whole corpus (every
// file of MANIFEST.tsv, so other rigs and the second Bandai session compete too): the original must
// come first. Resampled 30 -> 20 and 30 -> 60 fps; trimmed by 10 % at each end; Gaussian noise of
// 0.2 degrees on every rotation channel of every frame (larger noise: see README "Similarity
// ranking").
TEST(RankingTest, NearDuplicatesFindTheirOriginalFirst) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles();
  std::vector<Signature> sigs;
  std::vector<Clip> clips;
  std::vector<std::size_t> bandai;
  for (const auto& f : files) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f;
    auto s = Analyze(*clip);
    ASSERT_TRUE(s.ok()) << f;
    if (f.string().find("labelled/bandai-namco-1") != std::string::npos) {
      bandai.push_back(sigs.size());
    }
    sigs.push_back(std::move(s).value());
    clips.push_back(std::move(clip).value());
  }
  ASSERT_EQ(bandai.size(), 90u);
  const RankingIndex index = RankingIndex::Build(FeaturesOf(sigs));
  std::mt19937 rng(20261214);
  const char* kinds[] = {"resampled to 20 fps", "resampled to 60 fps", "trimmed 10%", "noise"};
  int failures[4] = {0, 0, 0, 0};
  for (std::size_t i : bandai) {
    const Clip& c = clips[i];
    Clip variants[4] = {Resample(c, 1.0 / 20), Resample(c, 1.0 / 60), Trim(c, 0.10),
                        AddRotationNoise(c, 0.2, rng)};
    for (int v = 0; v < 4; ++v) {
      auto s = Analyze(variants[v]);
      ASSERT_TRUE(s.ok());
      const auto r = RankSimilar(*s, sigs, index);
      ASSERT_FALSE(r.empty());
      if (r.front().index != i) {
        ++failures[v];
        ADD_FAILURE() << files[i].filename() << " " << kinds[v] << ": first is "
                      << files[r.front().index].filename();
      }
    }
  }
  for (int v = 0; v < 4; ++v)
    std::printf("near duplicates %s: %d of 90 not first\n", kinds[v], failures[v]);
}

// The same CMU trial on two rigs: iClone CC_Base (100 joints, 60 fps) and CMU (31 joints,
// 120 fps). Through the canonical mapping each ranks the other first among all corpus clips,
// and the answer says which mapping was used and which joints were left out.
TEST(RankingTest, CmuTrialOnTwoRigsRanksEachOtherFirst) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles();
  std::vector<Signature> sigs;
  std::size_t cmu = files.size(), icl = files.size();
  for (const auto& f : files) {
    if (f.filename() == "cmu_01_01_fairmotion_120fps.bvh") cmu = sigs.size();
    if (f.filename() == "cmu_iclone_001_01_playground.bvh") icl = sigs.size();
    sigs.push_back(AnalyzeFile(f));
  }
  ASSERT_LT(cmu, files.size());
  ASSERT_LT(icl, files.size());
  const RankingIndex index = RankingIndex::Build(FeaturesOf(sigs));
  for (auto [q, want] : {std::pair{cmu, icl}, std::pair{icl, cmu}}) {
    const auto r = RankSimilar(sigs[q], sigs, index, q);
    ASSERT_FALSE(r.empty());
    EXPECT_EQ(r.front().index, want)
        << files[q].filename() << " ranked " << files[r.front().index].filename() << " first";
    const Comparison& c = r.front().comparison;
    EXPECT_TRUE(c.cross_rig);
    EXPECT_EQ(c.mapping, q == cmu ? "canonical:cmu->iclone" : "canonical:iclone->cmu");
    EXPECT_FALSE(c.unmatched_joints.empty());
    std::printf("%s: first %s, distance %.3f (second %.3f), %zu joints left out\n",
                files[q].filename().c_str(), files[r.front().index].filename().c_str(), c.distance,
                r[1].comparison.distance, c.unmatched_joints.size());
  }
}

}  // namespace
}  // namespace motiondb
