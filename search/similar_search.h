// FindSimilar's answer, without gRPC: the query's signature (stored, computed, or from the
// candidate index's memory), the ranking on the path the library's size and state choose, the
// filters, the optional mirrored search, and the paper's verdict on each result. The service
// (server/similarity_handler.cc) only converts the request and the answer to and from the
// proto. docs/search.md describes the paths.
//
// Paths (RankingCache::Plan decides):
// - exact: a small library (fewer than SearchOptions::min_clips signatures) is ranked whole
//   by RankingIndex (engine/ranking.h), as motiondb eval-retrieval ranks;
// - index: a large library's candidate index (ann_index.h) proposes candidates, re-ranked by
//   the exact fused distance;
// - scan: a large library whose index is still being built or loaded streams every feature
//   row once per query (slower, exact fused distance) instead of answering UNAVAILABLE.
//
// Thread-safe: any number of queries run concurrently (the cache and the repository are).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/clip.h"
#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "engine/status.h"
#include "search/ranking_cache.h"
#include "search/similar_filter.h"
#include "storage/repository.h"

namespace motiondb::search {

struct SimilarRequest {
  // The query: a stored clip by id (left out of its own results), or a clip the caller parsed
  // (not stored; `clip` must outlive the call). Exactly one of them.
  std::string clip_id;
  const Clip* clip = nullptr;
  // The analysis a query without a stored signature gets, and the signatures ranked against.
  AnalysisOptions analysis;
  SignatureSettings settings;
  SimilarityRule rule = SimilarityRule::kJoints;
  ResultOrder order = ResultOrder::kVerdictFirst;
  int limit = 10;  // >= 1
  SimilarFilter filter;
  // Also rank the left/right mirror of the query (engine/mirror.h) and merge.
  bool mirrored = false;
};

struct SimilarResult {
  ClipInfo info;
  // Compare(query, clip) under the rule; `distance` is the ranking distance of the path.
  Comparison comparison;
  bool mirrored = false;  // found through the query's mirror
};

struct SimilarAnswer {
  std::vector<SimilarResult> results;  // at most limit, ordered by SortResults
  SearchPath path = SearchPath::kExact;
};

// The answer to `request`. `cancelled` is polled during long scans (a cancelled call returns
// kUnavailable "cancelled"). Errors: kInvalidArgument (no query, bad limit, a query rig without
// left/right joints for a mirrored search), kNotFound (the stored query clip), and the
// repository's.
Result<SimilarAnswer> FindSimilar(Repository& repo, RankingCache& cache,
                                  const SimilarRequest& request,
                                  const std::function<bool()>& cancelled);

// The one ordering of every path's results: with kVerdictFirst the clips the paper's verdict
// calls similar first; then by ranking distance ascending. Stable: ties keep the order they
// come in, which every path gives in clip id order (the exact path's RankingIndex::Rank also
// keeps the entry nearest by the fused distance first at an equal distance: a near duplicate
// stays at rank 1).
void SortResults(ResultOrder order, std::vector<SimilarResult>& results);

}  // namespace motiondb::search
