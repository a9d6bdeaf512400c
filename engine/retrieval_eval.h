// Measuring a ranking against labels: every clip of a labelled set is a query against all the
// others, ranked exactly as FindSimilar ranks (RankSimilar, ranking.h), and scored by how many
// of the clips ranked first share its label.
//
// Metrics (all in [0, 1], averaged over queries that have at least one other clip with their
// label):
// - precision@5: share of the 5 first results with the query's label (chance on the Bandai
//   set: 14/89 = 0.16);
// - mean average precision: mean over queries of the mean, over the positions of the relevant
//   results, of the precision up to that position;
// - top-1: share of queries whose first result has their label;
// - the paper's verdict as a classifier of unordered pairs: precision = same-label pairs among
//   the pairs it calls similar, recall = share of same-label pairs it calls similar.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "engine/status.h"

namespace motiondb {

// A label confusion in the top 5: how often a result labelled `result` was among the 5 first
// results of a query labelled `query`.
struct LabelConfusion {
  std::string query;
  std::string result;
  int count = 0;
};

struct RetrievalMetrics {
  int queries = 0;  // queries scored (with at least one relevant clip)
  double precision_at_5 = 0;
  double mean_average_precision = 0;
  double top1 = 0;
  int verdict_pairs = 0;         // unordered pairs the paper's verdict calls similar
  int verdict_same_label = 0;    // of those, pairs with one label
  int same_label_pairs = 0;      // unordered pairs with one label
  double verdict_precision = 0;  // verdict_same_label / verdict_pairs (0 when none)
  double verdict_recall = 0;     // verdict_same_label / same_label_pairs
  // Every (query label, result label) pair that differs, by count descending, then by labels.
  std::vector<LabelConfusion> confusions;
};

// ranked[q]: the other clips' indices in result order for query q. similar_pairs: the verdict's
// unordered similar pairs (i < j). labels.size() must equal ranked.size(); an index out of range
// is kInvalidArgument.
Result<RetrievalMetrics> ScoreRetrieval(
    std::span<const std::string> labels, const std::vector<std::vector<std::size_t>>& ranked,
    const std::vector<std::pair<std::size_t, std::size_t>>& similar_pairs);

// The label of a file from its name (without directory or extension): the first capture group
// of `pattern` (ECMAScript regex, searched anywhere in the stem); with an empty pattern, the
// {action} of dataset-N_{action}_{style}_{take}. No match, or a pattern without a capture
// group, is kInvalidArgument.
inline constexpr const char* kDefaultLabelPattern = "^dataset-\\d+_([^_]+)_";
// ok when `pattern` is empty or a valid regex with a capture group, else kInvalidArgument.
Status ValidateLabelPattern(const std::string& pattern);
Result<std::string> LabelFromFileName(const std::filesystem::path& file,
                                      const std::string& pattern = "");

// Cross-validation by group: each value of a group key in turn is held out; its clips are the
// queries, ranked against a library of all the other clips only (the RankingIndex, with its
// LibraryScales and re-ranking neighbours, is built without them), as a fresh recording meets
// a library it was not tuned on. kStyle and kTake read the {style} and {take} of
// dataset-N_{action}_{style}_{take} (GroupFromFileName).
enum class CrossValidation { kNone, kStyle, kTake };
const char* CrossValidationName(CrossValidation cv);  // "none", "style", "take"
Result<CrossValidation> ParseCrossValidation(const std::string& name);
// The clip's group under `cv` from its file name; kInvalidArgument when the name has no such
// part (or cv is kNone).
Result<std::string> GroupFromFileName(const std::filesystem::path& file, CrossValidation cv);

// Evaluates the default ranking over already analysed clips: builds the RankingIndex, ranks
// every clip against every other with RankSimilar (the query in the library, left out of its
// own answer, as FindSimilar by clip id does) and scores it.
Result<RetrievalMetrics> EvaluateRetrieval(std::span<const Signature> library,
                                           std::span<const std::string> labels,
                                           const RankingOptions& ranking = {},
                                           SimilarityRule rule = SimilarityRule::kJoints,
                                           ResultOrder order = ResultOrder::kDistance);

// Leave-one-group-out (CrossValidation): groups[i] is clip i's group; every group in turn is
// held out and its clips ranked (RankSimilar) against an index of the other clips only. A query
// is scored against the relevant clips of its library (same label, other groups). The verdict
// figures count each unordered pair of clips in different groups once. Fewer than 2 groups is
// kInvalidArgument.
Result<RetrievalMetrics> EvaluateRetrievalHeldOut(std::span<const Signature> library,
                                                  std::span<const std::string> labels,
                                                  std::span<const std::string> groups,
                                                  const RankingOptions& ranking = {},
                                                  SimilarityRule rule = SimilarityRule::kJoints,
                                                  ResultOrder order = ResultOrder::kDistance);

}  // namespace motiondb
