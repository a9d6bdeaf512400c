// Similarity (docs/method.md §4): the paper's verdict under both rules, name vs canonical matching,
// the signature distance, and the ranking quality it gives on the labelled Bandai set.
#include "engine/similarity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "engine/bvh_reader.h"
#include "engine/ranking.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

namespace fs = std::filesystem;

// A signature with the given joints, energies and fixed 2-way grouping: major = `major`.
Signature Handmade(const std::vector<std::string>& names, const std::vector<double>& energies,
                   const std::vector<int>& major) {
  Signature s;
  s.joint_names = names;
  s.mapping.rig = "test";
  s.mapping.canonical = names;
  JointGrouping& g = s.grouping;
  g.cluster_of_joint.assign(names.size(), 1);
  g.clusters.resize(2);
  for (int j : major) g.cluster_of_joint[j] = 0;
  for (std::size_t j = 0; j < names.size(); ++j) {
    g.clusters[g.cluster_of_joint[j]].joints.push_back(static_cast<int>(j));
  }
  for (Cluster& c : g.clusters) {
    double sum = 0, ss = 0;
    for (int j : c.joints) sum += energies[j];
    c.energy = sum / c.joints.size();
    for (int j : c.joints) ss += (energies[j] - c.energy) * (energies[j] - c.energy);
    c.stddev = std::sqrt(ss / c.joints.size());
  }
  s.features = energies;
  return s;
}

// a: major {A, B} with energies 10, 12 -> EC 11, sigma 1.
// b: major {A, B} with 10.5, 12.5   -> EC 11.5, sigma 1; |dEC| = 0.5 <= 1: similar.
// c: major {A, C} with 10.5, 12.5   -> same numbers, other joints: similar only by cardinality.
// d: major {A, B} with 13, 15       -> EC 14, |dEC| = 3 > 1: not similar under either rule.
TEST(SimilarityTest, PaperVerdictBothRules) {
  const std::vector<std::string> n = {"A", "B", "C", "D"};
  const Signature a = Handmade(n, {10, 12, 1, 2}, {0, 1});
  const Signature b = Handmade(n, {10.5, 12.5, 1, 2}, {0, 1});
  const Signature c = Handmade(n, {10.5, 1, 12.5, 2}, {0, 2});
  const Signature d = Handmade(n, {13, 15, 1, 2}, {0, 1});
  Comparison ab = Compare(a, b);
  EXPECT_TRUE(ab.similar);
  EXPECT_DOUBLE_EQ(ab.delta_energy, 0.5);
  EXPECT_EQ(ab.mapping, "name");
  EXPECT_FALSE(ab.cross_rig);
  EXPECT_TRUE(ab.unmatched_joints.empty());
  EXPECT_FALSE(Compare(a, c).similar);
  EXPECT_TRUE(Compare(a, c, SimilarityRule::kCardinality).similar);
  EXPECT_FALSE(Compare(a, d).similar);
  EXPECT_FALSE(Compare(a, d, SimilarityRule::kCardinality).similar);
  EXPECT_DOUBLE_EQ(Compare(a, d).delta_energy, 3);
  // A one-joint major group has sigma 0: only an equal EC is similar.
  const Signature e = Handmade(n, {10, 1, 1, 2}, {0});
  const Signature f = Handmade(n, {10.001, 1, 1, 2}, {0});
  EXPECT_TRUE(Compare(e, e).similar);
  EXPECT_FALSE(Compare(e, f).similar);
  EXPECT_STREQ(SimilarityRuleName(SimilarityRule::kJoints), "joints");
  EXPECT_STREQ(SimilarityRuleName(SimilarityRule::kCardinality), "cardinality");
}

// SignatureDistance is the pairwise fused distance with the default scales and the group
// weights: for vectors that differ only in their energy group, that group's weighted L1
// distance over its default scale.
TEST(SimilarityTest, DistanceIsFusedWithDefaultScales) {
  const std::vector<std::string> n = {"A", "B", "C", "D"};
  Signature a = Handmade(n, {10, 12, 1, 2}, {0, 1});
  Signature d = Handmade(n, {13, 15, 1, 2.5}, {0, 1});
  a.features.resize(FlatFeatureSize(), 0.0);
  d.features.resize(FlatFeatureSize(), 0.0);
  const double energy_scale = DefaultRankingScales().group[0] / kGroupWeights[0];
  EXPECT_NEAR(SignatureDistance(a, d), (3 + 3 + 0 + 0.5) / energy_scale, 1e-12);
  EXPECT_DOUBLE_EQ(SignatureDistance(d, a), SignatureDistance(a, d));
  EXPECT_DOUBLE_EQ(SignatureDistance(a, a), 0);
  EXPECT_DOUBLE_EQ(Compare(a, d).distance, SignatureDistance(a, d));
  // A pose difference adds its own scaled distance; travel has weight 0 and adds nothing.
  const int pose = static_cast<int>(FeatureGroup::kPose);
  d.features[GroupOffset(FeatureGroup::kPose)] = 0.5;
  EXPECT_NEAR(SignatureDistance(a, d),
              6.5 / energy_scale + kGroupWeights[pose] * 0.5 / DefaultRankingScales().group[pose],
              1e-12);
  const double without_travel = SignatureDistance(a, d);
  d.features[GroupOffset(FeatureGroup::kTravel)] = 0.5;
  EXPECT_EQ(kGroupWeights[static_cast<int>(FeatureGroup::kTravel)], 0);
  EXPECT_DOUBLE_EQ(SignatureDistance(a, d), without_travel);
}

// Different names for the same body parts: matched by canonical name; joints without a
// counterpart are reported and left out of the major-group comparison.
TEST(SimilarityTest, CrossRigMatchesByCanonicalName) {
  Signature a = Handmade({"Hips", "LeftUpLeg", "LeftLeg", "Spine"}, {10, 12, 1, 2}, {0, 1});
  a.mapping.canonical = {"hips", "left_upper_leg", "left_lower_leg", "spine"};
  a.mapping.rig = "cmu";
  Signature b =
      Handmade({"CC_Base_Hip", "CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_Tongue01", "X"},
               {10.5, 12.5, 1, 11, 0}, {0, 1, 3});
  b.mapping.canonical = {"hips", "left_upper_leg", "left_lower_leg", "", ""};
  b.mapping.rig = "iclone";
  // b's major EC = (10.5 + 12.5 + 11)/3 = 11.333, sigma = 0.850; a's EC 11, sigma 1.
  const Comparison c = Compare(a, b);
  EXPECT_TRUE(c.cross_rig);
  EXPECT_EQ(c.mapping, "canonical:cmu->iclone");
  EXPECT_EQ(c.unmatched_joints, (std::vector<std::string>{"a:Spine", "b:CC_Base_Tongue01", "b:X"}));
  EXPECT_TRUE(c.similar);
  EXPECT_NEAR(c.delta_energy, 1.0 / 3, 1e-12);
  EXPECT_FALSE(Compare(a, b, SimilarityRule::kCardinality).similar);  // 2 vs 3 major joints
}

Signature AnalyzeFile(const fs::path& f, const AnalysisOptions& o = {}) {
  auto clip = ReadBvhFile(f);
  EXPECT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
  if (!clip.ok()) return {};
  auto s = Analyze(*clip, o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(s).value() : Signature{};
}

TEST(SimilarityTest, RealClipsSameRigAndCrossRig) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path dir = testing::CorpusDir();
  const Signature walk = AnalyzeFile(dir / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  const Signature run = AnalyzeFile(dir / "labelled/bandai-namco-1/dataset-1_run_normal_001.bvh");
  const Comparison self = Compare(walk, walk);
  EXPECT_TRUE(self.similar);
  EXPECT_EQ(self.distance, 0);
  EXPECT_EQ(self.delta_energy, 0);
  const Comparison wr = Compare(walk, run);
  EXPECT_EQ(wr.mapping, "name");
  EXPECT_NEAR(wr.delta_energy, std::abs(walk.grouping.major().energy - run.grouping.major().energy),
              1e-12);
  EXPECT_GT(wr.distance, 0);
  EXPECT_DOUBLE_EQ(wr.distance, Compare(run, walk).distance);

  // The same CMU trial 01_01 on the CMU 31-joint and the iClone rig.
  const Signature cmu = AnalyzeFile(dir / "large/cmu_01_01_fairmotion_120fps.bvh");
  const Signature icl = AnalyzeFile(dir / "large/cmu_iclone_001_01_playground.bvh");
  const Comparison x = Compare(cmu, icl);
  EXPECT_TRUE(x.cross_rig);
  EXPECT_EQ(x.mapping, "canonical:cmu->iclone");
  // Every iClone twist / share / facial bone is unmatched, and CMU's LHipJoint too.
  EXPECT_NE(std::find(x.unmatched_joints.begin(), x.unmatched_joints.end(), "a:LHipJoint"),
            x.unmatched_joints.end());
  EXPECT_NE(
      std::find(x.unmatched_joints.begin(), x.unmatched_joints.end(), "b:CC_Base_L_ThighTwist01"),
      x.unmatched_joints.end());
  EXPECT_EQ(std::count(x.unmatched_joints.begin(), x.unmatched_joints.end(), "a:Hips"), 0);
}

// Sides with the same joint names in the same order take a shorter path in CompareSides; it
// must give what the general matching gives. The general path is reached with B's joints in
// another order (names, canonical names and major joints permuted alike: the same sets).
TEST(SimilarityTest, SameNamesPathMatchesTheGeneralMatching) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path dir = testing::CorpusDir() / "labelled/bandai-namco-1";
  std::vector<Signature> sigs;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".bvh") sigs.push_back(AnalyzeFile(e.path()));
    if (sigs.size() == 24) break;
  }
  ASSERT_GE(sigs.size(), 2u);
  int similar = 0, compared = 0;
  for (const Signature& a : sigs) {
    for (const Signature& b : sigs) {
      ASSERT_EQ(a.joint_names, b.joint_names);  // one rig
      const std::size_t n = b.joint_names.size();
      std::vector<std::string> names(n), canonical(n);
      std::vector<int> at(n);  // new index of joint j: reversed
      for (std::size_t j = 0; j < n; ++j) {
        at[j] = static_cast<int>(n - 1 - j);
        names[at[j]] = b.joint_names[j];
        canonical[at[j]] = b.mapping.canonical[j];
      }
      CompareSide permuted = SideOf(b);
      permuted.joint_names = names;
      permuted.canonical = canonical;
      std::vector<int> major;
      for (int j : permuted.major_joints) major.push_back(at[j]);
      permuted.major_joints = major;
      for (SimilarityRule rule : {SimilarityRule::kJoints, SimilarityRule::kCardinality}) {
        const Comparison fast = CompareSides(SideOf(a), SideOf(b), rule);
        const Comparison general = CompareSides(SideOf(a), permuted, rule);
        EXPECT_EQ(fast.similar, general.similar);
        EXPECT_EQ(fast.delta_energy, general.delta_energy);
        EXPECT_EQ(fast.mapping, general.mapping);
        EXPECT_EQ(fast.cross_rig, general.cross_rig);
        EXPECT_EQ(fast.unmatched_joints, general.unmatched_joints);
        similar += fast.similar ? 1 : 0;
        ++compared;
      }
    }
  }
  // Both verdicts occur, so the comparison is not vacuous.
  EXPECT_GT(similar, 0);
  EXPECT_LT(similar, compared);
}

// Ranking quality of the pairwise SignatureDistance (default scales, no re-ranking) on the
// labelled set: for each clip, the share of its 5 nearest other clips with the same action
// (chance = 14/89 = 0.16). The library ranking (RankSimilar) is pinned in retrieval_eval_test;
// this floor guards the pairwise distance on its own.
TEST(SimilarityTest, BandaiPrecisionAtFive) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_EQ(files.size(), 90u);
  std::vector<Signature> sigs;
  std::vector<std::string> action;
  for (const auto& f : files) {
    sigs.push_back(AnalyzeFile(f));
    const std::string stem = f.stem().string();  // dataset-1_{action}_{style}_001
    const auto a = stem.find('_') + 1;
    action.push_back(stem.substr(a, stem.find('_', a) - a));
  }
  double hits = 0;
  int strictly_similar_same = 0, strictly_similar = 0;
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    std::vector<std::pair<double, std::size_t>> d;
    for (std::size_t j = 0; j < sigs.size(); ++j) {
      if (j == i) continue;
      d.push_back({SignatureDistance(sigs[i], sigs[j]), j});
      if (j > i && Compare(sigs[i], sigs[j]).similar) {
        ++strictly_similar;
        strictly_similar_same += action[i] == action[j];
      }
    }
    std::sort(d.begin(), d.end());
    for (int k = 0; k < 5; ++k) hits += action[d[k].second] == action[i];
  }
  const double p5 = hits / (5.0 * sigs.size());
  std::printf(
      "Bandai precision@5 of SignatureDistance: %.3f; paper verdict: %d similar pairs, "
      "%d of them same action\n",
      p5, strictly_similar, strictly_similar_same);
  EXPECT_GT(p5, 0.75);
}

}  // namespace
}  // namespace motiondb
