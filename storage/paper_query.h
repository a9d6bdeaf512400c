// The paper's similarity criterion (docs/method.md) as every backend answers it: the keys a
// stored signature's major group is indexed by (clip_major), the query checked and planned,
// and the exact test and order applied in C++ so that every backend, and the bounded and
// unbounded queries, agree to the bit.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/signature.h"
#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb {

// The keys clip_major is indexed by: the major group's joint names (or canonical names),
// sorted byte-wise and joined by '\n' (BVH names cannot hold whitespace). The canonical key is
// empty when some major joint has no canonical name.
std::string MajorNameKey(const Signature& signature);
std::string MajorCanonicalKey(const Signature& signature);

// A query of the paper criterion (docs/method.md), checked: the major group's cluster
// energy and spread, the key its major set is stored under for this kind of match ("" when
// nothing can match, e.g. a canonical match with an unmapped major joint, or a limit of 0), and
// how many answers are wanted.
struct PaperQuery {
  double ec = 0;
  double sigma = 0;
  std::string key;
  std::optional<int> limit;  // nullopt: every match
  // The |EC difference| to a stored major group of EC `other_ec` and spread `other_sigma` when
  // it is within both spreads, else nullopt. Tested here in C++ so that every backend (and the
  // bounded and unbounded queries) agree to the bit.
  std::optional<double> Delta(double other_ec, double other_sigma) const;
  // Appends the stored row (clip id, name, EC, spread) to `out` when it passes Delta; returns
  // whether it did.
  bool Keep(std::string clip_id, std::string name, double other_ec, double other_sigma,
            std::vector<PaperCandidate>& out) const;
  // Puts `candidates` in the order every FindPaperSimilar answers in (nearest in EC first, ties
  // by clip id) and keeps the first `limit`.
  void Finish(std::vector<PaperCandidate>& candidates) const;
};
// The paper-criterion candidate query the clip_major indexes exist for: clip id, name, EC and
// spread of the rows with settings = parameter 1, the match's key column (major_key or
// canonical_key) = parameter 2 and ec BETWEEN parameters 3 and 4 (ec - sigma, ec + sigma).
// `placeholder` is the dialect's parameter prefix ("?" for SQLite, "$" for PostgreSQL). The
// schema tests check that its plans use the indexes.
std::string PaperRangeSql(MajorMatch match, std::string_view placeholder);

// kInvalidArgument for a query without a finite major group or a negative limit.
Result<PaperQuery> PlanPaperQuery(const Signature& query, MajorMatch match,
                                  std::optional<int> limit = std::nullopt);

}  // namespace motiondb
