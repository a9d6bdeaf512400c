#include "engine/ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "engine/numeric_limits.h"

namespace motiondb {

RankingScales DefaultRankingScales() {
  // Measured (ranking_test LibraryScalesOfBandaiMatchDefaults prints and pins them).
  RankingScales s;
  s.group = {37.7127,  0.460731,  1.39951,  0.564596, 0.454415,
             0.717383, 0.0799999, 0.785398, 0.933405, 0.974953};
  return s;
}

double GroupScaleFloor(FeatureGroup g) { return g == FeatureGroup::kTurn ? kTurnScaleFloor : 0; }

double GroupDistance(std::span<const double> a, std::span<const double> b, FeatureGroup g) {
  const std::span<const double> x = GroupSpan(a, g);
  const std::span<const double> y = GroupSpan(b, g);
  if (x.empty() || y.empty()) return 0;
  double d = 0;
  if (g == FeatureGroup::kEnergy) {
    for (std::size_t i = 0; i < x.size(); ++i) d += std::abs(x[i] - y[i]);
    return d;
  }
  for (std::size_t i = 0; i < x.size(); ++i) d += (x[i] - y[i]) * (x[i] - y[i]);
  return std::sqrt(d);
}

double FusedDistance(std::span<const double> a, std::span<const double> b,
                     const RankingScales& scales) {
  double d = 0;
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    if (kGroupWeights[g] == 0) continue;
    d += kGroupWeights[g] * GroupDistance(a, b, static_cast<FeatureGroup>(g)) / scales.group[g];
  }
  return d;
}

namespace {

// The sort key of a distance: NaN (a stored row from before the rule for numbers) sorts after
// every number, so a sort stays a strict weak order and the answer ascending.
double OrderKey(double d) { return std::isnan(d) ? std::numeric_limits<double>::infinity() : d; }

// a before b: by key, ties by index.
bool Before(double da, std::size_t ia, double db, std::size_t ib) {
  const double ka = OrderKey(da), kb = OrderKey(db);
  return ka != kb ? ka < kb : ia < ib;
}

double Median(std::vector<double> v) {
  std::erase_if(v, [](double d) { return std::isnan(d); });  // not a distance: left out
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  return (hi + *std::max_element(v.begin(), v.begin() + mid)) / 2;
}

// Up to `cap` indices spread evenly over [0, n).
std::vector<std::size_t> Sample(std::size_t n, std::size_t cap) {
  std::vector<std::size_t> out;
  if (n <= cap) {
    out.resize(n);
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  for (std::size_t i = 0; i < cap; ++i) out.push_back(i * n / cap);
  return out;
}

constexpr std::size_t kScaleSample = 512;

}  // namespace

RankingScales LibraryScales(std::span<const std::vector<double>> library) {
  if (library.size() < 2) return DefaultRankingScales();
  const std::vector<std::size_t> idx = Sample(library.size(), kScaleSample);
  RankingScales s;
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    std::vector<double> d;
    d.reserve(idx.size() * (idx.size() - 1) / 2);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      for (std::size_t j = i + 1; j < idx.size(); ++j) {
        d.push_back(GroupDistance(library[idx[i]], library[idx[j]], static_cast<FeatureGroup>(g)));
      }
    }
    const double m = std::max(Median(std::move(d)), GroupScaleFloor(static_cast<FeatureGroup>(g)));
    s.group[g] = m >= kMinRankingScale ? m : 1.0;
  }
  return s;
}

RankingIndex RankingIndex::Build(std::span<const std::vector<double>> library,
                                 const RankingOptions& options) {
  RankingIndex index;
  index.features_.assign(library.begin(), library.end());
  index.options_ = options;
  index.scales_ = LibraryScales(library);
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    // A weight w turns scale s into s / w; w = 0 gives an infinite scale: the group counts 0.
    index.scales_.group[g] = options.weights[g] > 0 ? index.scales_.group[g] / options.weights[g]
                                                    : std::numeric_limits<double>::infinity();
  }
  const std::size_t n = library.size();
  std::vector<double> all;
  std::vector<std::vector<double>> dist(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      dist[i][j] = dist[j][i] = FusedDistance(library[i], library[j], index.scales_);
      all.push_back(dist[i][j]);
    }
  }
  const double median = Median(std::move(all));
  index.fused_median_ = median >= kMinRankingScale ? median : 1.0;
  const std::size_t k = std::min<std::size_t>(std::max(0, options.rerank_k), n ? n - 1 : 0);
  if (k == 0) return index;
  index.neighbours_.resize(n);
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::iota(order.begin(), order.end(), 0);
    // The entry itself first (distance 0 and tie-broken by being i), then its k nearest.
    std::partial_sort(order.begin(), order.begin() + k + 1, order.end(),
                      [&](std::size_t a, std::size_t b) {
                        const double da = a == i ? -1 : dist[i][a];
                        const double db = b == i ? -1 : dist[i][b];
                        return Before(da, a, db, b);
                      });
    index.neighbours_[i].assign(order.begin(), order.begin() + k + 1);
    std::sort(index.neighbours_[i].begin(), index.neighbours_[i].end());
  }
  return index;
}

std::vector<RankedEntry> RankingIndex::Rank(std::span<const double> query,
                                            std::optional<std::size_t> self) const {
  const std::size_t n = features_.size();
  std::vector<RankedEntry> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i].index = i;
    out[i].fused = FusedDistance(query, features_[i], scales_);
    out[i].distance = out[i].fused;
  }
  if (!neighbours_.empty()) {
    const std::size_t k = neighbours_.front().size() - 1;
    // The query's own set, like an entry's: its k + 1 nearest entries. For a query in the
    // library that is itself + its k nearest; for an outside query its nearest entry (for a near
    // duplicate: the original) stands where "itself" would.
    std::vector<RankedEntry> by_fused = out;
    if (self) by_fused[*self].fused = -1;
    const std::size_t take = std::min(n, k + 1);
    std::partial_sort(by_fused.begin(), by_fused.begin() + take, by_fused.end(),
                      [](const RankedEntry& a, const RankedEntry& b) {
                        return Before(a.fused, a.index, b.fused, b.index);
                      });
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < take; ++i) mine.push_back(by_fused[i].index);
    std::sort(mine.begin(), mine.end());
    const double mix = options_.rerank_mix;
    for (std::size_t i = 0; i < n; ++i) {
      const std::vector<std::size_t>& theirs = neighbours_[i];
      std::size_t common = 0;
      for (std::size_t a = 0, b = 0; a < mine.size() && b < theirs.size();) {
        if (mine[a] == theirs[b]) {
          ++common, ++a, ++b;
        } else if (mine[a] < theirs[b]) {
          ++a;
        } else {
          ++b;
        }
      }
      const double jaccard =
          1.0 - static_cast<double>(common) / (mine.size() + theirs.size() - common);
      out[i].distance = (1 - mix) * out[i].fused / fused_median_ + mix * jaccard;
    }
  }
  if (self && *self < n) out.erase(out.begin() + *self);
  std::sort(out.begin(), out.end(), [](const RankedEntry& a, const RankedEntry& b) {
    return Before(a.distance, a.index, b.distance, b.index);
  });
  if (!neighbours_.empty() && !out.empty()) {
    // Re-ranking must not demote the nearest entry by the fused distance (a near duplicate's
    // original shares fewer neighbours with it than two typical clips of one kind do): it stays
    // first, with the smallest final distance.
    auto nearest = std::min_element(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return Before(a.fused, a.index, b.fused, b.index);
    });
    nearest->distance = out.front().distance;
    std::rotate(out.begin(), nearest, nearest + 1);
  }
  return out;
}

std::vector<SimilarMatch> RankSimilar(const Signature& query, std::span<const Signature> library,
                                      const RankingIndex& index, std::optional<std::size_t> self,
                                      SimilarityRule rule, ResultOrder order) {
  std::vector<SimilarMatch> out;
  if (index.size() != library.size()) return out;
  const std::vector<RankedEntry> ranked = index.Rank(query.features, self);
  out.reserve(ranked.size());
  for (const RankedEntry& r : ranked) {
    SimilarMatch m;
    m.index = r.index;
    m.comparison = Compare(query, library[r.index], rule);
    m.comparison.distance = r.distance;
    out.push_back(std::move(m));
  }
  if (order == ResultOrder::kDistance) return out;
  // Stable: inside each part the ranking order is kept.
  std::stable_partition(out.begin(), out.end(),
                        [](const SimilarMatch& m) { return m.comparison.similar; });
  return out;
}

}  // namespace motiondb
