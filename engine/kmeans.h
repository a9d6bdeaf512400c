// Exact one-dimensional k-means (docs/method.md §3): the partition of the values into k clusters
// with globally minimal within-cluster sum of squares, by dynamic programming as in
// Ckmeans.1d.dp (Wang & Song 2011). Deterministic; no random seeding.
#pragma once

#include <span>
#include <vector>

#include "engine/status.h"

namespace motiondb {

struct KMeans1DResult {
  // cluster[i] is the cluster of values[i]; clusters are numbered by ascending value
  // (0 = lowest). Every cluster is non-empty.
  std::vector<int> cluster;
  int k = 0;
  std::vector<double> centers;  // mean of each cluster, ascending
  double within_ss = 0.0;       // total within-cluster sum of squares
};

// k is clamped to [1, number of distinct values]. Empty input or k < 1 is kInvalidArgument;
// non-finite values are kInvalidArgument.
Result<KMeans1DResult> ExactKMeans1D(std::span<const double> values, int k);

}  // namespace motiondb
