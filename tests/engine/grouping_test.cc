// Joint grouping: clusters by descending mean, EC and population sigma, edit limits at the
// midpoints, and the automatic K rule.
#include "engine/grouping.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "engine/bvh_reader.h"
#include "engine/energy.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

// Sorted: 0.1 | 1, 1.2 | 9.5, 10 is the exact 3-means optimum (SS 0.145; the next best,
// 0.1 1 1.2 | 9.5 | 10, has 0.687).
const std::vector<double> kEnergies = {10, 9.5, 1, 1.2, 0.1};

TEST(GroupingTest, FixedKClustersByDescendingMean) {
  GroupingOptions o;
  o.clusters = 3;
  auto g = GroupJoints(kEnergies, o);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  ASSERT_EQ(g->clusters.size(), 3u);
  EXPECT_EQ(g->cluster_of_joint, (std::vector<int>{0, 0, 1, 1, 2}));
  EXPECT_EQ(g->major().joints, (std::vector<int>{0, 1}));
  EXPECT_TRUE(g->is_major(1));
  EXPECT_FALSE(g->is_major(2));
  EXPECT_DOUBLE_EQ(g->clusters[0].energy, 9.75);
  EXPECT_DOUBLE_EQ(g->clusters[0].stddev, 0.25);  // population, not sample (0.354)
  EXPECT_NEAR(g->clusters[1].energy, 1.1, 1e-12);
  EXPECT_NEAR(g->clusters[1].stddev, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(g->clusters[2].energy, 0.1);
  EXPECT_DOUBLE_EQ(g->clusters[2].stddev, 0);
}

// Midpoints: (9.75 + 1.1)/2 = 5.425 and (1.1 + 0.1)/2 = 0.6. The major group has no upper
// bound; the lowest cluster falls to 0.
TEST(GroupingTest, EditLimitsAreMidpointsToNeighbours) {
  GroupingOptions o;
  o.clusters = 3;
  auto g = GroupJoints(kEnergies, o);
  ASSERT_TRUE(g.ok());
  const auto& L = g->limits;
  ASSERT_EQ(L.size(), 5u);
  EXPECT_TRUE(std::isinf(L[0].upper));
  EXPECT_TRUE(std::isinf(L[0].may_rise));
  EXPECT_NEAR(L[0].lower, 5.425, 1e-12);
  EXPECT_NEAR(L[0].may_fall, 4.575, 1e-12);
  EXPECT_NEAR(L[1].may_fall, 4.075, 1e-12);
  EXPECT_NEAR(L[2].upper, 5.425, 1e-12);
  EXPECT_NEAR(L[2].may_rise, 4.425, 1e-12);
  EXPECT_NEAR(L[2].lower, 0.6, 1e-12);
  EXPECT_NEAR(L[2].may_fall, 0.4, 1e-12);
  EXPECT_NEAR(L[3].may_rise, 4.225, 1e-12);
  EXPECT_NEAR(L[3].may_fall, 0.6, 1e-12);
  EXPECT_NEAR(L[4].upper, 0.6, 1e-12);
  EXPECT_NEAR(L[4].may_rise, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(L[4].lower, 0);
  EXPECT_DOUBLE_EQ(L[4].may_fall, 0.1);
}

// Total SS 97.66; K=2 leaves 0.81 (<= 10 %), so the rule stops at 2.
TEST(GroupingTest, AutomaticKPicksSmallestKExplainingNinetyPercent) {
  EXPECT_EQ(AutomaticClusterCount(kEnergies), 2);
  auto g = GroupJoints(kEnergies, {});
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->clusters.size(), 2u);
  EXPECT_EQ(g->major().joints, (std::vector<int>{0, 1}));
  // Evenly spread values never reach 10 % before K = 4: 1..10, K=2 leaves 24 %, K=3 10.9 %.
  std::vector<double> even;
  for (int i = 1; i <= 10; ++i) even.push_back(i);
  EXPECT_EQ(AutomaticClusterCount(even), 4);
  EXPECT_EQ(AutomaticClusterCount(std::vector<double>{3, 3, 3}), 1);
  EXPECT_EQ(AutomaticClusterCount(std::vector<double>{1, 2}), 2);
}

TEST(GroupingTest, FixedKIsClampedToDistinctValues) {
  GroupingOptions o;
  o.clusters = 5;
  auto g = GroupJoints(std::vector<double>{0, 0, 4, 4}, o);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->clusters.size(), 2u);
  EXPECT_EQ(g->cluster_of_joint, (std::vector<int>{1, 1, 0, 0}));
  auto single = GroupJoints(std::vector<double>{0, 0, 0}, o);
  ASSERT_TRUE(single.ok());
  ASSERT_EQ(single->clusters.size(), 1u);
  EXPECT_TRUE(std::isinf(single->limits[0].upper));
  EXPECT_EQ(single->limits[0].may_fall, 0);
}

TEST(GroupingTest, RejectsBadInput) {
  EXPECT_FALSE(GroupJoints(std::vector<double>{}, {}).ok());
  EXPECT_FALSE(GroupJoints(std::vector<double>{1, -0.5}, {}).ok());
  EXPECT_FALSE(GroupJoints(std::vector<double>{1, std::nan("")}, {}).ok());
  GroupingOptions o;
  o.clusters = -1;
  EXPECT_FALSE(GroupJoints(std::vector<double>{1, 2}, o).ok());
}

// Pins the measurement quoted in grouping.h: how the automatic rule splits the Bandai clips.
TEST(GroupingTest, BandaiAutomaticK) {
  MOTIONDB_REQUIRE_CORPUS();
  const auto files = testing::CorpusFiles("labelled/bandai-namco-1");
  ASSERT_EQ(files.size(), 90u);
  std::map<int, int> k_count, major_count;
  for (const auto& f : files) {
    auto clip = ReadBvhFile(f);
    ASSERT_TRUE(clip.ok()) << f << ": " << clip.status().ToString();
    std::vector<double> e;
    for (const JointEnergy& j : ComputeJointEnergies(*clip, {})) e.push_back(j.energy);
    auto g = GroupJoints(e, {});
    ASSERT_TRUE(g.ok());
    ++k_count[static_cast<int>(g->clusters.size())];
    ++major_count[static_cast<int>(g->major().joints.size())];
  }
  EXPECT_EQ(k_count, (std::map<int, int>{{2, 7}, {3, 68}, {4, 15}}));
  EXPECT_EQ(major_count.begin()->first, 1);
  EXPECT_EQ(major_count.rbegin()->first, 9);
  int seen = 0, median = 0;
  for (const auto& [size, n] : major_count) {
    seen += n;
    if (median == 0 && seen >= 45) median = size;
  }
  EXPECT_EQ(median, 4);
}

}  // namespace
}  // namespace motiondb

namespace motiondb {
namespace {

// A clip that does not move gets no major group from floating-point noise: its two identical
// frames give energies around 1e-16, and k-means used to pick a "major" joint among them.
TEST(GroupingTest, ClipWithoutMotionHasNoMajorGroup) {
  const std::vector<double> noise = {1.1e-16, 3.4e-16, 0.0, 2.2e-16, 1e-12};
  EXPECT_FALSE(HasMotion(noise));
  for (int k : {0, 3}) {
    auto g = GroupJoints(noise, GroupingOptions{k});
    ASSERT_TRUE(g.ok());
    ASSERT_EQ(g->clusters.size(), 1u) << "k " << k;
    EXPECT_EQ(g->clusters[0].joints.size(), noise.size());
  }
  EXPECT_TRUE(HasMotion(std::vector<double>{0.0, 2e-9}));

  MOTIONDB_REQUIRE_CORPUS();
  auto clip = ReadBvhFile(testing::CorpusDir() / "variety/geno_bind_6ch_all_joints.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status().ToString();
  auto still = Analyze(*clip);
  ASSERT_TRUE(still.ok()) << still.status().ToString();
  EXPECT_FALSE(still->HasMotion());
  EXPECT_TRUE(still->MajorJointNames().empty());
  EXPECT_EQ(still->grouping.clusters.size(), 1u);
  auto moving = Analyze(
      *ReadBvhFile(testing::CorpusDir() / "labelled/bandai-namco-1/dataset-1_bow_active_001.bvh"));
  ASSERT_TRUE(moving.ok());
  EXPECT_TRUE(moving->HasMotion());
  EXPECT_FALSE(moving->MajorJointNames().empty());
  // The paper's verdict needs a major group on both sides.
  EXPECT_FALSE(Compare(*still, *still).similar);
}

}  // namespace
}  // namespace motiondb
