// Joint grouping (paper 3.2, docs/method.md §3): clusters of joint energies, cluster 0 = the major
// group (highest mean energy), and per-joint edit limits (the paper's D_ij).
#pragma once

#include <span>
#include <vector>

#include "engine/status.h"

namespace motiondb {

struct GroupingOptions {
  // Number of clusters. 0 = automatic (AutomaticClusterCount below). A fixed K is clamped to
  // the number of distinct energy values. Negative is kInvalidArgument.
  int clusters = 0;
};

// The automatic rule, deterministic: K = the smallest K in 2 .. min(kAutoMaxClusters,
// distinct values) - 1 whose exact k-means within-cluster sum of squares is at most
// kAutoWithinFraction of the total sum of squares, else min(kAutoMaxClusters, distinct).
// One distinct value (or zero spread) gives K = 1.
// Measured on the 90 clips of labelled/bandai-namco-1 (22 joints, rotvec, per-second): K = 2
// in 7 clips, 3 in 68, 4 in 15; the major group holds 1 to 9 joints (median 4). Fractions
// 0.05 / 0.20 give K mostly 4 / 2 and major groups up to 8 / 9 joints; 0.10 keeps a small
// major group with a real middle cluster (pinned by grouping_test's BandaiAutomaticK).
inline constexpr int kAutoMaxClusters = 6;
inline constexpr double kAutoWithinFraction = 0.10;
int AutomaticClusterCount(std::span<const double> energies);

// "No motion": a clip whose largest joint energy is at most kNoMotionEnergy (absolute, in the
// energy's own units: about 2e-7 degrees per second per unit weight with the default range of
// motion) does not move; the differences between its energies are floating-point noise (a
// clip of identical frames gets energies around 1e-16). Its joints form one cluster, and it
// has no major group: HasMotion is false, and Signature::MajorJointNames is empty.
inline constexpr double kNoMotionEnergy = 1e-9;
bool HasMotion(std::span<const double> energies);

struct Cluster {
  std::vector<int> joints;  // joint indices, ascending
  double energy = 0.0;      // EC: mean of the members' energies
  double stddev = 0.0;      // population standard deviation of the members' energies
};

// How far a joint's energy may move before it would cross into a neighbouring cluster: it
// stays in its cluster while its energy is within [lower, upper], the midpoints to the
// neighbouring clusters' means. Below the lowest cluster there is no bound: lower = 0 there,
// so may_fall = energy. Above the highest cluster upper is +infinity.
struct EditLimit {
  double lower = 0.0;
  double upper = 0.0;     // may be +infinity
  double may_rise = 0.0;  // upper - energy
  double may_fall = 0.0;  // energy - lower
};

struct JointGrouping {
  std::vector<int> cluster_of_joint;  // per joint; 0 = major
  std::vector<Cluster> clusters;      // by descending mean energy
  std::vector<EditLimit> limits;      // per joint

  const Cluster& major() const { return clusters.front(); }
  bool is_major(int joint) const { return cluster_of_joint[joint] == 0; }
};

// Energies must be finite and non-negative; empty input is kInvalidArgument. Energies without
// motion (HasMotion false) give one cluster of every joint, whatever options.clusters asks.
Result<JointGrouping> GroupJoints(std::span<const double> energies, const GroupingOptions& options);

}  // namespace motiondb
