// The ranking distance behind FindSimilar: a fusion of per-group feature distances
// (motion_features.h), each divided by its typical value over the library, optionally refined
// by k-reciprocal re-ranking, with the paper's verdict (similarity.h) ordering strictly similar
// clips first (docs/method.md §4).
//
// Why a fusion: each group alone ranks poorly (the per-axis energies give P@5 ~0.69 on the
// labelled Bandai set) and the groups are in unrelated units. Dividing a group's distance by
// its median over library pairs makes the groups count equally without a tuned weight; the
// numbers measured for each group are in README.md, "Similarity ranking".
//
// Two ways to use it:
// - Pairwise: FusedDistance(a, b, scales) with DefaultRankingScales() (medians measured on
//   labelled/bandai-namco-1, rotvec, per-second) or scales from a library. Symmetric, >= 0,
//   0 for equal features. This is what SignatureDistance returns.
// - Over a library: RankingIndex::Build(library features) computes the library's own scales and
//   each entry's nearest neighbours once; RankingIndex::Rank(query) then ranks every entry. The
//   index holds copies of the feature vectors; rebuild it when the library changes.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "engine/motion_features.h"
#include "engine/similarity.h"

namespace motiondb {

// What each group's distance is divided by. All > 0.
struct RankingScales {
  std::array<double, kFeatureGroupCount> group{};
};

// Medians of the group distances over all pairs of labelled/bandai-namco-1 (90 clips, rotvec,
// per-second), raised to GroupScaleFloor (kTurn: that set has no turning action, its floor
// applies), measured by ranking_test (LibraryScalesOfBandaiMatchDefaults pins them).
RankingScales DefaultRankingScales();

// The distance of one group: L1 for kEnergy (the paper-style distance of energy signatures),
// Euclidean for the others (kDistribution: Hellinger). A group absent from either vector (an
// older layout: GroupSpan) counts 0.
double GroupDistance(std::span<const double> a, std::span<const double> b, FeatureGroup g);

// How much each group counts in the fused distance, in FeatureGroup order. 1 but for three
// groups, each moved the same way by a greedy search over {0, 0.5, 1, 2} run separately on
// each Bandai set (cross-validated; the smaller move kept): kEnergy 0.5 (its L1 over 63
// values is dominated by the overall intensity, which kDistribution leaves out), kTravel 0
// (speed is told by kContact, kStance and kHeading as well; the search on either set dropped
// it) and kStance 2. Measured effect: docs/ranking.md.
inline constexpr std::array<double, kFeatureGroupCount> kGroupWeights = {0.5, 1, 0, 1, 1,
                                                                         1,   2, 1, 1, 1};

// Sum over groups of kGroupWeights * GroupDistance / scale (a group of weight 0 is not
// computed).
double FusedDistance(std::span<const double> a, std::span<const double> b,
                     const RankingScales& scales);

// The least a group's scale may be, in the group's units (0: no floor). kTurn: pi/4 (45
// degrees). A group that is 0 for most clips of a library (nobody turns) has a median
// difference of a few degrees of sway; divided by that, sway would weigh as much as a whole
// group and outvote the rest (measured on labelled/bandai-namco-1, P@5 0.856 -> 0.760 with
// the plain median; 15 degrees: 0.829, 30: 0.849, 45: 0.853, 90: 0.844; docs/ranking.md).
inline constexpr double kTurnScaleFloor = 0.7853981633974483;
double GroupScaleFloor(FeatureGroup g);

// Per group, the median GroupDistance over pairs of `library` (all pairs up to 512 entries,
// else 512 entries spread evenly over the library: deterministic), raised to GroupScaleFloor.
// A group whose scale is still below kMinRankingScale (numeric_limits.h; e.g. every clip lacks
// the group) gets scale 1. Fewer than 2 entries: DefaultRankingScales().
RankingScales LibraryScales(std::span<const std::vector<double>> library);

struct RankingOptions {
  // k-reciprocal re-ranking: final = (1 - rerank_mix) * fused / median(fused) + rerank_mix *
  // Jaccard distance between the query's and the candidate's sets of k nearest (each set
  // includes the entry itself; an outside query's set is its k + 1 nearest entries). Two clips
  // of one kind share neighbours even where their own distance is noisy. The entry nearest by
  // the fused distance is kept first (so a near duplicate finds its original at rank 1).
  // rerank_k = 0 turns it off.
  int rerank_k = 10;
  double rerank_mix = 0.5;
  // Multiplies each group's scaled distance; 1 = the parameter-free default, 0 leaves the
  // group out (for ablations). Must be >= 0.
  std::array<double, kFeatureGroupCount> weights = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  static_assert(kFeatureGroupCount == 10, "one weight per group");
};

struct RankedEntry {
  std::size_t index = 0;  // into the library
  double distance = 0;    // final ranking distance (>= 0)
  double fused = 0;       // FusedDistance with the library's scales
};

class RankingIndex {
 public:
  RankingIndex() = default;
  // Copies the feature vectors, computes LibraryScales and each entry's k nearest entries.
  // Cost: O(n^2) distances (a brute-force pass; fine for the eval and small libraries).
  static RankingIndex Build(std::span<const std::vector<double>> library,
                            const RankingOptions& options = {});

  // Every library entry except `self` (the query's own index when it is in the library),
  // ascending by distance, ties by index. A NaN distance (only a stored row from before the
  // rule for numbers can give one) sorts after every number.
  std::vector<RankedEntry> Rank(std::span<const double> query,
                                std::optional<std::size_t> self = std::nullopt) const;

  const RankingScales& scales() const { return scales_; }
  std::size_t size() const { return features_.size(); }

 private:
  std::vector<std::vector<double>> features_;
  RankingScales scales_;
  RankingOptions options_;
  double fused_median_ = 1;
  std::vector<std::vector<std::size_t>> neighbours_;  // per entry: itself + its k nearest
};

// One FindSimilar answer: a library entry with the paper's verdict and the ranking distance.
struct SimilarMatch {
  std::size_t index = 0;  // into the library
  // Compare(query, entry): verdict, |EC difference|, mapping used, joints left out. Its
  // `distance` is replaced by the ranking distance (RankedEntry::distance).
  Comparison comparison;
};

// The order of a FindSimilar answer.
enum class ResultOrder {
  // Default: by RankingIndex::Rank's distance alone; the paper's verdict is reported on each
  // result but does not reorder. (Putting strictly similar clips first, as docs/method.md §4 reads,
  // costs top-1 on the Bandai set, 0.833 -> 0.800, and breaks near duplicates: a resampled or
  // noisy copy often fails the verdict against its original while another clip passes it.)
  kDistance,
  // docs/method.md §4 literally: strictly similar first, then the rest, each part by distance.
  kVerdictFirst,
};

// What FindSimilar returns, ordered as `order` says. `index` must have been built from
// the features of the same `library`, in the same order; `self` is the query's own index when
// it is in the library (it is left out). An index of another size gives an empty answer.
std::vector<SimilarMatch> RankSimilar(const Signature& query, std::span<const Signature> library,
                                      const RankingIndex& index,
                                      std::optional<std::size_t> self = std::nullopt,
                                      SimilarityRule rule = SimilarityRule::kJoints,
                                      ResultOrder order = ResultOrder::kDistance);

}  // namespace motiondb
