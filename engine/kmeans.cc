#include "engine/kmeans.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace motiondb {

// Dynamic programming over the sorted distinct values (Wang & Song 2011): D[q][i] is the
// least within-cluster sum of squares of the first i+1 distinct values in q+1 clusters, and
// the last cluster of that optimum starts at B[q][i]. Running it on distinct values with their
// multiplicities as weights keeps equal energies in one cluster, so every cluster is a
// non-empty interval of distinct values whenever k <= distinct count.
Result<KMeans1DResult> ExactKMeans1D(std::span<const double> values, int k) {
  if (values.empty()) return InvalidArgument("k-means needs at least one value");
  if (k < 1) return InvalidArgument("k-means needs k >= 1, got " + std::to_string(k));
  for (double v : values) {
    if (!std::isfinite(v)) return InvalidArgument("k-means values must be finite");
  }

  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> u;                 // distinct values, ascending
  std::vector<double> weight;            // multiplicity of each
  std::vector<int> slot(values.size());  // index into u of each input value
  for (std::size_t idx : order) {
    if (u.empty() || values[idx] != u.back()) {
      u.push_back(values[idx]);
      weight.push_back(0);
    }
    weight.back() += 1;
    slot[idx] = static_cast<int>(u.size()) - 1;
  }
  const int m = static_cast<int>(u.size());
  k = std::min(k, m);

  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> cost(k, std::vector<double>(m, kInf));
  std::vector<std::vector<int>> start(k, std::vector<int>(m, 0));
  for (int q = 0; q < k; ++q) {
    // Row q only needs i >= q (q+1 clusters need q+1 values) and i <= m-k+q (room for the rest).
    for (int i = q; i <= m - k + q; ++i) {
      // Grow the last cluster [j, i] leftwards, updating its weighted mean and SS in place
      // (numerically stable, unlike differences of prefix sums of squares).
      double w = 0, mean = 0, ss = 0;
      double best = kInf;
      int best_j = i;
      for (int j = i; j >= q; --j) {
        const double wn = w + weight[j];
        const double delta = u[j] - mean;
        mean += delta * weight[j] / wn;
        ss += weight[j] * delta * (u[j] - mean);
        w = wn;
        const double prev = q == 0 ? (j == 0 ? 0.0 : kInf) : cost[q - 1][j - 1];
        if (prev == kInf) continue;
        const double c = prev + ss;
        if (c < best) {
          best = c;
          best_j = j;
        }
      }
      cost[q][i] = best;
      start[q][i] = best_j;
    }
  }

  // Backtrack the cluster boundaries over distinct values.
  std::vector<int> cluster_of_slot(m, 0);
  int end = m - 1;
  for (int q = k - 1; q >= 0; --q) {
    const int s = start[q][end];
    for (int i = s; i <= end; ++i) cluster_of_slot[i] = q;
    end = s - 1;
  }

  KMeans1DResult r;
  r.k = k;
  r.cluster.resize(values.size());
  std::vector<double> sum(k, 0.0), count(k, 0.0);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int c = cluster_of_slot[slot[i]];
    r.cluster[i] = c;
    sum[c] += values[i];
    count[c] += 1;
  }
  r.centers.resize(k);
  for (int c = 0; c < k; ++c) r.centers[c] = sum[c] / count[c];
  r.within_ss = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double d = values[i] - r.centers[r.cluster[i]];
    r.within_ss += d * d;
  }
  return r;
}

}  // namespace motiondb
