// CandidateEmbedding's prepared approximate distance (ApproxQuery, float32, vectorised) against
// the double reference ApproxFusedDistance (Decode, then FusedDistance) on real corpus
// features: the values agree within 1e-4 relative, and the ranking they induce over the corpus
// differs only between candidates whose reference distances are that close; a query of an
// older layout falls back to the reference.
#include "engine/candidate_embedding.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "engine/bvh_reader.h"
#include "engine/signature.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

constexpr double kRelTolerance = 1e-4;  // float32 sums of <= 63 terms: ~1e-6 in practice

struct Fitted {
  std::vector<std::vector<double>> features;
  CandidateEmbedding embedding;
  std::vector<std::vector<std::uint8_t>> codes;
};

// Every 3rd corpus file (84 of 250, every rig): analysis and the fit stay ~2 s in Release.
Fitted FitOnCorpus() {
  Fitted f;
  const auto files = testing::CorpusFiles();
  for (std::size_t i = 0; i < files.size(); i += 3) {
    auto clip = ReadBvhFile(files[i]);
    EXPECT_TRUE(clip.ok()) << files[i];
    if (!clip.ok()) continue;
    auto s = Analyze(*clip);
    EXPECT_TRUE(s.ok()) << files[i];
    if (s.ok()) f.features.push_back(s->features);
  }
  auto e = CandidateEmbedding::Fit(f.features, 8);
  EXPECT_TRUE(e.ok()) << e.status().ToString();
  if (e.ok()) f.embedding = std::move(e).value();
  for (const auto& v : f.features) {
    std::vector<std::uint8_t> c(f.embedding.code_size());
    f.embedding.Encode(v, c);
    f.codes.push_back(std::move(c));
  }
  return f;
}

TEST(CandidateEmbeddingTest, ApproxQueryAgreesWithTheReferenceAndKeepsTheRanking) {
  MOTIONDB_REQUIRE_CORPUS();
  const Fitted f = FitOnCorpus();
  ASSERT_GE(f.features.size(), 30u);
  const std::size_t n = f.features.size();
  double worst_rel = 0;
  std::size_t same_order = 0, swapped_pairs = 0;
  double widest_swap = 0;  // the largest relative reference gap of a pair the kernel swapped
  for (std::size_t q = 0; q < n; ++q) {
    const CandidateEmbedding::ApproxQuery prepared = f.embedding.PrepareApprox(f.features[q]);
    std::vector<double> ref(n), fast(n);
    for (std::size_t j = 0; j < n; ++j) {
      ref[j] = f.embedding.ApproxFusedDistance(f.features[q], f.codes[j]);
      fast[j] = prepared.Distance(f.codes[j]);
      ASSERT_TRUE(std::isfinite(fast[j]));
      const double rel = std::abs(fast[j] - ref[j]) / std::max(ref[j], 1e-9);
      worst_rel = std::max(worst_rel, rel);
      EXPECT_LE(std::abs(fast[j] - ref[j]), kRelTolerance * ref[j] + 1e-6)
          << "query " << q << " candidate " << j << ": " << fast[j] << " vs " << ref[j];
    }
    std::vector<std::size_t> by_ref(n), by_fast(n);
    std::iota(by_ref.begin(), by_ref.end(), 0);
    std::iota(by_fast.begin(), by_fast.end(), 0);
    std::stable_sort(by_ref.begin(), by_ref.end(),
                     [&](std::size_t a, std::size_t b) { return ref[a] < ref[b]; });
    std::stable_sort(by_fast.begin(), by_fast.end(),
                     [&](std::size_t a, std::size_t b) { return fast[a] < fast[b]; });
    same_order += by_ref == by_fast;
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = 0; b < n; ++b) {
        if (ref[a] < ref[b] && fast[a] > fast[b]) {
          ++swapped_pairs;
          widest_swap = std::max(widest_swap, (ref[b] - ref[a]) / std::max(ref[b], 1e-9));
        }
      }
    }
  }
  std::printf(
      "%zu corpus clips: worst relative difference %.2e; identical ranking for %zu of %zu "
      "queries, %zu swapped pairs (widest reference gap %.2e relative)\n",
      n, worst_rel, same_order, n, swapped_pairs, widest_swap);
  // A swap can only happen between candidates the reference puts within the tolerance.
  EXPECT_LE(widest_swap, 2 * kRelTolerance);

  // A version-2 row (energy + distribution only) falls back to the reference, which reads only
  // the prefix all layouts share.
  const std::vector<double> old_layout(f.features[0].begin(), f.features[0].begin() + 66);
  const CandidateEmbedding::ApproxQuery old_query = f.embedding.PrepareApprox(old_layout);
  for (const auto& c : f.codes) {
    EXPECT_EQ(old_query.Distance(c), f.embedding.ApproxFusedDistance(old_layout, c));
  }
}

}  // namespace
}  // namespace motiondb
