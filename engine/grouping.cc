#include "engine/grouping.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/kmeans.h"

namespace motiondb {

namespace {

double TotalSumOfSquares(std::span<const double> v) {
  double mean = 0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return ss;
}

int DistinctCount(std::span<const double> v) {
  std::vector<double> s(v.begin(), v.end());
  std::sort(s.begin(), s.end());
  return static_cast<int>(std::unique(s.begin(), s.end()) - s.begin());
}

}  // namespace

int AutomaticClusterCount(std::span<const double> energies) {
  const int distinct = DistinctCount(energies);
  if (distinct <= 1) return 1;
  const double total = TotalSumOfSquares(energies);
  if (!(total > 0)) return 1;
  const int max_k = std::min(kAutoMaxClusters, distinct);
  for (int k = 2; k < max_k; ++k) {
    const auto r = ExactKMeans1D(energies, k);
    if (r.ok() && r->within_ss <= kAutoWithinFraction * total) return k;
  }
  return max_k;
}

bool HasMotion(std::span<const double> energies) {
  for (double e : energies) {
    if (e > kNoMotionEnergy) return true;
  }
  return false;
}

Result<JointGrouping> GroupJoints(std::span<const double> energies,
                                  const GroupingOptions& options) {
  if (energies.empty()) return InvalidArgument("grouping needs at least one joint energy");
  for (double e : energies) {
    if (!std::isfinite(e) || e < 0) {
      return InvalidArgument("joint energies must be finite and >= 0");
    }
  }
  if (options.clusters < 0) {
    return InvalidArgument("cluster count must be >= 0 (0 = automatic), got " +
                           std::to_string(options.clusters));
  }
  // Without motion the energies' differences are noise: no cluster would mean anything.
  const int k = !HasMotion(energies)    ? 1
                : options.clusters == 0 ? AutomaticClusterCount(energies)
                                        : options.clusters;
  Result<KMeans1DResult> km = ExactKMeans1D(energies, k);
  if (!km.ok()) return km.status();

  // k-means numbers clusters by ascending mean; the grouping wants descending (0 = major).
  const int n_clusters = km->k;
  JointGrouping g;
  g.cluster_of_joint.resize(energies.size());
  g.clusters.resize(n_clusters);
  for (std::size_t i = 0; i < energies.size(); ++i) {
    const int c = n_clusters - 1 - km->cluster[i];
    g.cluster_of_joint[i] = c;
    g.clusters[c].joints.push_back(static_cast<int>(i));
  }
  for (Cluster& c : g.clusters) {
    double sum = 0;
    for (int j : c.joints) sum += energies[j];
    c.energy = sum / static_cast<double>(c.joints.size());
    double ss = 0;
    for (int j : c.joints) ss += (energies[j] - c.energy) * (energies[j] - c.energy);
    c.stddev = std::sqrt(ss / static_cast<double>(c.joints.size()));
  }

  // A joint stays in its cluster between the midpoints to the neighbouring means.
  g.limits.resize(energies.size());
  for (std::size_t i = 0; i < energies.size(); ++i) {
    const int c = g.cluster_of_joint[i];
    EditLimit& l = g.limits[i];
    l.upper = c == 0 ? std::numeric_limits<double>::infinity()
                     : 0.5 * (g.clusters[c].energy + g.clusters[c - 1].energy);
    l.lower = c == n_clusters - 1 ? 0.0 : 0.5 * (g.clusters[c].energy + g.clusters[c + 1].energy);
    // The optimum is consistent with its midpoints; max() only absorbs rounding.
    l.may_rise = std::max(0.0, l.upper - energies[i]);
    l.may_fall = std::max(0.0, energies[i] - l.lower);
  }
  return g;
}

}  // namespace motiondb
