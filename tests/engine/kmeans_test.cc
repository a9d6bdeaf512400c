// Exact 1-D k-means against brute force over every set partition (not only contiguous ones),
// so the test also proves that the optimum is a partition into intervals of sorted values.
#include "engine/kmeans.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

namespace motiondb {
namespace {

double PartitionCost(const std::vector<double>& v, const std::vector<int>& label, int k) {
  std::vector<double> sum(k, 0), cnt(k, 0);
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum[label[i]] += v[i];
    cnt[label[i]] += 1;
  }
  double ss = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double d = v[i] - sum[label[i]] / cnt[label[i]];
    ss += d * d;
  }
  return ss;
}

// Minimum within-SS over all partitions of v into exactly k non-empty blocks, enumerated as
// restricted growth strings.
double BruteForce(const std::vector<double>& v, int k) {
  const int n = static_cast<int>(v.size());
  std::vector<int> a(n, 0);
  double best = std::numeric_limits<double>::infinity();
  // Recursive enumeration: a[i] <= max(a[0..i-1]) + 1.
  auto rec = [&](auto&& self, int i, int used) -> void {
    if (n - i < k - used) return;  // cannot reach k blocks any more
    if (i == n) {
      if (used == k) best = std::min(best, PartitionCost(v, a, k));
      return;
    }
    for (int b = 0; b <= std::min(used, k - 1); ++b) {
      a[i] = b;
      self(self, i + 1, std::max(used, b + 1));
    }
  };
  rec(rec, 0, 0);
  return best;
}

int Distinct(const std::vector<double>& v) {
  return static_cast<int>(std::set<double>(v.begin(), v.end()).size());
}

void CheckWellFormed(const std::vector<double>& v, const KMeans1DResult& r) {
  ASSERT_EQ(r.cluster.size(), v.size());
  ASSERT_EQ(static_cast<int>(r.centers.size()), r.k);
  std::vector<int> count(r.k, 0);
  for (int c : r.cluster) {
    ASSERT_GE(c, 0);
    ASSERT_LT(c, r.k);
    ++count[c];
  }
  for (int c = 0; c < r.k; ++c) EXPECT_GT(count[c], 0) << "empty cluster " << c;
  for (int c = 1; c < r.k; ++c) EXPECT_LT(r.centers[c - 1], r.centers[c]);
  // Numbered by ascending value: a larger value never sits in a lower cluster.
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (std::size_t j = 0; j < v.size(); ++j) {
      if (v[i] < v[j]) {
        EXPECT_LE(r.cluster[i], r.cluster[j]);
      }
      if (v[i] == v[j]) {
        EXPECT_EQ(r.cluster[i], r.cluster[j]);
      }
    }
  }
  EXPECT_NEAR(r.within_ss, PartitionCost(v, r.cluster, r.k), 1e-9 * (1 + r.within_ss));
}

TEST(KMeansTest, MatchesBruteForceOnRandomSmallInputs) {
  std::mt19937 rng(20070101);
  std::uniform_real_distribution<double> real(0.0, 10.0);
  std::uniform_int_distribution<int> small(0, 4);  // forces ties
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 9;
    std::vector<double> v(n);
    for (double& x : v) x = trial % 3 == 0 ? small(rng) : real(rng);
    for (int k = 1; k <= n; ++k) {
      auto r = ExactKMeans1D(v, k);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      const int expect_k = std::min(k, Distinct(v));
      EXPECT_EQ(r->k, expect_k);
      CheckWellFormed(v, *r);
      const double brute = BruteForce(v, expect_k);
      EXPECT_NEAR(r->within_ss, brute, 1e-9 * (1 + brute)) << "n=" << n << " k=" << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST(KMeansTest, TenValuesAgainstBruteForce) {
  const std::vector<double> v = {0.1, 7.5, 0.3, 3.2, 3.3, 9.9, 0.2, 5.0, 7.4, 3.1};
  for (int k = 1; k <= 5; ++k) {
    auto r = ExactKMeans1D(v, k);
    ASSERT_TRUE(r.ok());
    CheckWellFormed(v, *r);
    EXPECT_NEAR(r->within_ss, BruteForce(v, k), 1e-9) << k;
  }
}

// A case Lloyd's iteration from a bad start gets wrong; the exact answer is known.
TEST(KMeansTest, KnownOptimum) {
  const std::vector<double> v = {1, 2, 3, 10, 11, 12, 30};
  auto r = ExactKMeans1D(v, 3);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->cluster, (std::vector<int>{0, 0, 0, 1, 1, 1, 2}));
  EXPECT_DOUBLE_EQ(r->centers[0], 2);
  EXPECT_DOUBLE_EQ(r->centers[1], 11);
  EXPECT_DOUBLE_EQ(r->centers[2], 30);
  EXPECT_DOUBLE_EQ(r->within_ss, 4);
}

TEST(KMeansTest, ClampsKToDistinctValues) {
  const std::vector<double> v = {2, 2, 5, 5, 5};
  auto r = ExactKMeans1D(v, 4);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->k, 2);
  EXPECT_EQ(r->cluster, (std::vector<int>{0, 0, 1, 1, 1}));
  EXPECT_DOUBLE_EQ(r->within_ss, 0);
  auto one = ExactKMeans1D(std::vector<double>{3, 3, 3}, 3);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->k, 1);
}

TEST(KMeansTest, LargeInputIsOptimalAgainstContiguousSplits) {
  // n = 300, k = 2: compare with the best of all n-1 contiguous cuts of the sorted values.
  std::mt19937 rng(7);
  std::lognormal_distribution<double> d(0, 1);
  std::vector<double> v(300);
  for (double& x : v) x = d(rng);
  auto r = ExactKMeans1D(v, 2);
  ASSERT_TRUE(r.ok());
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t cut = 1; cut < s.size(); ++cut) {
    std::vector<int> lab(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) lab[i] = i < cut ? 0 : 1;
    best = std::min(best, PartitionCost(s, lab, 2));
  }
  EXPECT_NEAR(r->within_ss, best, 1e-9 * best);
  auto r6 = ExactKMeans1D(v, 6);
  ASSERT_TRUE(r6.ok());
  CheckWellFormed(v, *r6);
  EXPECT_LT(r6->within_ss, r->within_ss);
}

TEST(KMeansTest, RejectsBadInput) {
  EXPECT_EQ(ExactKMeans1D(std::vector<double>{}, 2).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ExactKMeans1D(std::vector<double>{1, 2}, 0).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_FALSE(ExactKMeans1D(std::vector<double>{1, std::nan("")}, 1).ok());
  EXPECT_FALSE(
      ExactKMeans1D(std::vector<double>{1, std::numeric_limits<double>::infinity()}, 1).ok());
}

}  // namespace
}  // namespace motiondb
