// Similarity of two signatures (paper 4, docs/method.md §4).
//
// The paper's verdict: similar when the major groups hold the same joints (compared by name,
// or by canonical name across rigs) and |EC_a0 - EC_b0| <= min(sigma_a0, sigma_b0). The option
// kCardinality keeps the abstract's weaker reading (same number of major joints).
//
// The verdict alone is very strict, so queries return a ranked list: strictly similar first,
// then by SignatureDistance ascending.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/signature.h"

namespace motiondb {

enum class SimilarityRule { kJoints, kCardinality };
// "joints" | "cardinality". Test-only: the server spells the rule through the proto enum.
const char* SimilarityRuleName(SimilarityRule r);

struct Comparison {
  bool similar = false;     // the paper's verdict
  double delta_energy = 0;  // |EC_a0 - EC_b0|
  double distance = 0;      // SignatureDistance(a, b) (RankSimilar: the ranking distance)
  bool cross_rig = false;   // joints were matched by canonical name
  std::string mapping;      // "name" or "canonical:<rigA>-><rigB>"
  std::vector<std::string> unmatched_joints;  // joints of either clip left out of the match,
                                              // as "a:NAME" / "b:NAME"
};

// Matching: when at least half of the smaller skeleton's joint names also occur in the other,
// joints are matched by name; otherwise by canonical name (MapSkeleton), and joints without a
// canonical name or without a counterpart are unmatched. Rule kJoints compares the major groups
// restricted to matched joints (they must be equal and non-empty); kCardinality compares the
// sizes of the full major groups. Both also need |EC_a0 - EC_b0| <= min(sigma_a0, sigma_b0).

Comparison Compare(const Signature& a, const Signature& b,
                   SimilarityRule rule = SimilarityRule::kJoints);

// What Compare reads of one signature besides its features, as views: a caller that keeps
// these fields in another form (the server's in-memory clip store) compares without building
// a Signature. The pointed-to data must outlive the call.
struct CompareSide {
  std::span<const std::string> joint_names;
  std::span<const std::string> canonical;  // JointMapping::canonical, per joint
  std::string_view rig;                    // JointMapping::rig
  bool has_major = false;                  // grouping.clusters not empty
  std::span<const int> major_joints;       // grouping.major().joints
  double major_energy = 0;
  double major_stddev = 0;
};
CompareSide SideOf(const Signature& s);
// Compare without the distance (left 0; the caller knows its own): the same verdict,
// delta_energy, mapping and unmatched joints as Compare(a, b, rule).
Comparison CompareSides(const CompareSide& a, const CompareSide& b,
                        SimilarityRule rule = SimilarityRule::kJoints);

// Distance for ranking, pairwise: FusedDistance (ranking.h) of the signatures' feature vectors
// with DefaultRankingScales() (a group missing from a shorter, older vector counts 0).
// Symmetric, >= 0, 0 for identical features. A query over a library should use RankingIndex /
// RankSimilar (ranking.h), which scale by the library's own statistics and re-rank.
double SignatureDistance(const Signature& a, const Signature& b);

}  // namespace motiondb
