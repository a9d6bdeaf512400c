// Compare on views (CompareSides, engine/similarity.h) against the std::set formulation it
// replaced, written out here as the reference: the same verdict, delta_energy, mapping and
// unmatched joints on pairs of real corpus clips of every rig, by both rules.
#include <gtest/gtest.h>

#include <set>

#include "engine/bvh_reader.h"
#include "engine/ranking.h"
#include "engine/similarity.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

std::set<std::string> RefMajorKeys(const Signature& s, const std::vector<std::string>& keys,
                                   const std::set<std::string>& shared) {
  std::set<std::string> out;
  if (s.grouping.clusters.empty()) return out;
  for (int j : s.grouping.major().joints) {
    if (shared.count(keys[j])) out.insert(keys[j]);
  }
  return out;
}

// The implementation before CompareSides, kept verbatim in substance.
Comparison ReferenceCompare(const Signature& a, const Signature& b, SimilarityRule rule) {
  Comparison c;
  c.distance = SignatureDistance(a, b);
  if (a.grouping.clusters.empty() || b.grouping.clusters.empty()) return c;
  const std::set<std::string> names_b(b.joint_names.begin(), b.joint_names.end());
  std::size_t shared_names = 0;
  for (const std::string& n : a.joint_names) shared_names += names_b.count(n);
  const std::size_t smaller = std::min(a.joint_names.size(), b.joint_names.size());
  const bool by_name = shared_names > 0 && 2 * shared_names >= smaller;
  c.cross_rig = !by_name;
  c.mapping = by_name ? "name" : "canonical:" + a.mapping.rig + "->" + b.mapping.rig;
  const std::vector<std::string> ka = by_name ? a.joint_names : a.mapping.canonical;
  const std::vector<std::string> kb = by_name ? b.joint_names : b.mapping.canonical;
  const std::set<std::string> set_a(ka.begin(), ka.end());
  const std::set<std::string> set_b(kb.begin(), kb.end());
  std::set<std::string> shared;
  for (const std::string& k : set_a) {
    if (!k.empty() && set_b.count(k)) shared.insert(k);
  }
  for (std::size_t i = 0; i < ka.size(); ++i) {
    if (!shared.count(ka[i])) c.unmatched_joints.push_back("a:" + a.joint_names[i]);
  }
  for (std::size_t i = 0; i < kb.size(); ++i) {
    if (!shared.count(kb[i])) c.unmatched_joints.push_back("b:" + b.joint_names[i]);
  }
  const Cluster& ma = a.grouping.major();
  const Cluster& mb = b.grouping.major();
  c.delta_energy = std::abs(ma.energy - mb.energy);
  const bool close = c.delta_energy <= std::min(ma.stddev, mb.stddev);
  if (rule == SimilarityRule::kCardinality) {
    c.similar = close && ma.joints.size() == mb.joints.size();
  } else {
    const auto major_a = RefMajorKeys(a, ka, shared);
    const auto major_b = RefMajorKeys(b, kb, shared);
    c.similar = close && !major_a.empty() && major_a == major_b;
  }
  return c;
}

void ExpectSame(const Comparison& got, const Comparison& want, bool with_distance) {
  EXPECT_EQ(got.similar, want.similar);
  EXPECT_EQ(got.delta_energy, want.delta_energy);  // bit for bit
  if (with_distance) {
    EXPECT_EQ(got.distance, want.distance);
  }
  EXPECT_EQ(got.cross_rig, want.cross_rig);
  EXPECT_EQ(got.mapping, want.mapping);
  EXPECT_EQ(got.unmatched_joints, want.unmatched_joints);
}

TEST(CompareSidesTest, SameAnswersAsTheSetFormulationOnCorpusPairs) {
  MOTIONDB_REQUIRE_CORPUS();
  // Every 3rd corpus file: all rigs (CMU, Mixamo, Bandai, iClone, GAMES-105) take part.
  std::vector<Signature> sigs;
  const auto files = testing::CorpusFiles();
  for (std::size_t i = 0; i < files.size(); i += 3) {
    auto clip = ReadBvhFile(files[i]);
    ASSERT_TRUE(clip.ok()) << files[i];
    auto sig = Analyze(*clip);
    ASSERT_TRUE(sig.ok()) << files[i];
    sigs.push_back(std::move(*sig));
  }
  ASSERT_GE(sigs.size(), 30u);
  Signature no_major = sigs[0];
  no_major.grouping.clusters.clear();
  sigs.push_back(no_major);
  int similar = 0, cross = 0;
  for (const Signature& a : sigs) {
    for (const Signature& b : sigs) {
      for (SimilarityRule rule : {SimilarityRule::kJoints, SimilarityRule::kCardinality}) {
        const Comparison want = ReferenceCompare(a, b, rule);
        ExpectSame(Compare(a, b, rule), want, true);
        ExpectSame(CompareSides(SideOf(a), SideOf(b), rule), want, false);
        similar += want.similar ? 1 : 0;
        cross += want.cross_rig ? 1 : 0;
      }
    }
  }
  EXPECT_GE(similar, static_cast<int>(2 * (sigs.size() - 1)));  // each clip with itself
  EXPECT_GT(cross, 100);                                        // rigs were matched canonically
}

}  // namespace
}  // namespace motiondb
