#include "engine/retrieval_eval.h"

#include <algorithm>
#include <map>
#include <regex>
#include <set>

#include "engine/ranking.h"

namespace motiondb {

namespace {

// The ranking figures of the queries q with relevant[q] > 0 (relevant[q]: how many clips the
// query could find with its label), and the top-5 confusions.
Status ScoreLists(std::span<const std::string> labels,
                  const std::vector<std::vector<std::size_t>>& ranked,
                  std::span<const int> relevant, RetrievalMetrics& m) {
  const std::size_t n = labels.size();
  double p5 = 0, ap_sum = 0, top1 = 0;
  std::map<std::pair<std::string, std::string>, int> confused;
  for (std::size_t q = 0; q < n; ++q) {
    for (std::size_t r : ranked[q]) {
      if (r >= n) return InvalidArgument("ranked index out of range");
    }
    if (relevant[q] == 0) continue;
    ++m.queries;
    int hits = 0, hits5 = 0;
    double ap = 0;
    for (std::size_t pos = 0; pos < ranked[q].size(); ++pos) {
      if (labels[ranked[q][pos]] != labels[q]) {
        if (pos < 5) ++confused[{labels[q], labels[ranked[q][pos]]}];
        continue;
      }
      ++hits;
      if (pos < 5) ++hits5;
      if (pos == 0) top1 += 1;
      ap += static_cast<double>(hits) / (pos + 1);
    }
    p5 += hits5 / 5.0;
    ap_sum += ap / relevant[q];
  }
  if (m.queries > 0) {
    m.precision_at_5 = p5 / m.queries;
    m.mean_average_precision = ap_sum / m.queries;
    m.top1 = top1 / m.queries;
  }
  for (const auto& [pair, count] : confused)
    m.confusions.push_back({pair.first, pair.second, count});
  std::stable_sort(
      m.confusions.begin(), m.confusions.end(),
      [](const LabelConfusion& a, const LabelConfusion& b) { return a.count > b.count; });
  return Status::Ok();
}

void ScoreVerdict(RetrievalMetrics& m) {
  if (m.verdict_pairs)
    m.verdict_precision = static_cast<double>(m.verdict_same_label) / m.verdict_pairs;
  if (m.same_label_pairs) {
    m.verdict_recall = static_cast<double>(m.verdict_same_label) / m.same_label_pairs;
  }
}

}  // namespace

Result<RetrievalMetrics> ScoreRetrieval(
    std::span<const std::string> labels, const std::vector<std::vector<std::size_t>>& ranked,
    const std::vector<std::pair<std::size_t, std::size_t>>& similar_pairs) {
  const std::size_t n = labels.size();
  if (ranked.size() != n) {
    return InvalidArgument("ranked lists (" + std::to_string(ranked.size()) + ") and labels (" +
                           std::to_string(n) + ") differ in number");
  }
  RetrievalMetrics m;
  std::vector<int> relevant(n, 0);
  for (std::size_t q = 0; q < n; ++q) {
    for (std::size_t j = 0; j < n; ++j) relevant[q] += j != q && labels[j] == labels[q];
  }
  if (Status st = ScoreLists(labels, ranked, relevant, m); !st.ok()) return st;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) m.same_label_pairs += labels[i] == labels[j];
  }
  for (const auto& [i, j] : similar_pairs) {
    if (i >= n || j >= n) return InvalidArgument("similar pair index out of range");
    ++m.verdict_pairs;
    m.verdict_same_label += labels[i] == labels[j];
  }
  ScoreVerdict(m);
  return m;
}

const char* CrossValidationName(CrossValidation cv) {
  switch (cv) {
    case CrossValidation::kNone:
      return "none";
    case CrossValidation::kStyle:
      return "style";
    case CrossValidation::kTake:
      return "take";
  }
  return "?";
}

Result<CrossValidation> ParseCrossValidation(const std::string& name) {
  for (CrossValidation cv :
       {CrossValidation::kNone, CrossValidation::kStyle, CrossValidation::kTake}) {
    if (name == CrossValidationName(cv)) return cv;
  }
  return InvalidArgument("expected none, style or take, found '" + name + "'");
}

Result<std::string> GroupFromFileName(const std::filesystem::path& file, CrossValidation cv) {
  static const std::regex re("^dataset-\\d+_[^_]+_([^_]+)_([^_]+)$", std::regex::ECMAScript);
  const std::string stem = file.stem().string();
  std::smatch match;
  if (cv == CrossValidation::kNone || !std::regex_search(stem, match, re)) {
    return InvalidArgument("file name '" + stem + "' has no " + CrossValidationName(cv) +
                           " (dataset-N_{action}_{style}_{take})");
  }
  return match[cv == CrossValidation::kStyle ? 1 : 2].str();
}

Status ValidateLabelPattern(const std::string& pattern) {
  if (pattern.empty()) return Status::Ok();
  try {
    const std::regex re(pattern, std::regex::ECMAScript);
    if (re.mark_count() < 1) {
      return InvalidArgument("label pattern '" + pattern + "' has no capture group");
    }
  } catch (const std::regex_error& e) {
    return InvalidArgument("bad label pattern '" + pattern + "': " + e.what());
  }
  return Status::Ok();
}

Result<std::string> LabelFromFileName(const std::filesystem::path& file,
                                      const std::string& pattern) {
  const std::string stem = file.stem().string();
  std::regex re;
  try {
    re = std::regex(pattern.empty() ? kDefaultLabelPattern : pattern, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    return InvalidArgument("bad label pattern '" + pattern + "': " + e.what());
  }
  if (re.mark_count() < 1) {
    return InvalidArgument("label pattern '" + pattern + "' has no capture group");
  }
  std::smatch match;
  if (!std::regex_search(stem, match, re) || !match[1].matched) {
    return InvalidArgument("file name '" + stem + "' does not match the label pattern");
  }
  return match[1].str();
}

Result<RetrievalMetrics> EvaluateRetrieval(std::span<const Signature> library,
                                           std::span<const std::string> labels,
                                           const RankingOptions& ranking, SimilarityRule rule,
                                           ResultOrder order) {
  if (labels.size() != library.size()) {
    return InvalidArgument("labels and clips differ in number");
  }
  std::vector<std::vector<double>> features;
  features.reserve(library.size());
  for (const Signature& s : library) features.push_back(s.features);
  const RankingIndex index = RankingIndex::Build(features, ranking);
  std::vector<std::vector<std::size_t>> ranked(library.size());
  std::vector<std::pair<std::size_t, std::size_t>> similar;
  for (std::size_t q = 0; q < library.size(); ++q) {
    for (const SimilarMatch& m : RankSimilar(library[q], library, index, q, rule, order)) {
      ranked[q].push_back(m.index);
      if (m.comparison.similar && q < m.index) similar.push_back({q, m.index});
    }
  }
  return ScoreRetrieval(labels, ranked, similar);
}

Result<RetrievalMetrics> EvaluateRetrievalHeldOut(std::span<const Signature> library,
                                                  std::span<const std::string> labels,
                                                  std::span<const std::string> groups,
                                                  const RankingOptions& ranking,
                                                  SimilarityRule rule, ResultOrder order) {
  const std::size_t n = library.size();
  if (labels.size() != n || groups.size() != n) {
    return InvalidArgument("labels, groups and clips differ in number");
  }
  const std::set<std::string> values(groups.begin(), groups.end());
  if (values.size() < 2) return InvalidArgument("cross-validation needs at least 2 groups");
  std::vector<std::vector<std::size_t>> ranked(n);
  std::vector<int> relevant(n, 0);
  std::set<std::pair<std::size_t, std::size_t>> similar;
  for (const std::string& held : values) {
    std::vector<std::size_t> kept;  // library clips: every other group
    for (std::size_t i = 0; i < n; ++i) {
      if (groups[i] != held) kept.push_back(i);
    }
    std::vector<Signature> part;
    std::vector<std::vector<double>> features;
    for (std::size_t i : kept) {
      part.push_back(library[i]);
      features.push_back(library[i].features);
    }
    const RankingIndex index = RankingIndex::Build(features, ranking);
    for (std::size_t q = 0; q < n; ++q) {
      if (groups[q] != held) continue;
      for (std::size_t i : kept) relevant[q] += labels[i] == labels[q];
      for (const SimilarMatch& m :
           RankSimilar(library[q], part, index, std::nullopt, rule, order)) {
        const std::size_t r = kept[m.index];
        ranked[q].push_back(r);
        if (m.comparison.similar) similar.insert({std::min(q, r), std::max(q, r)});
      }
    }
  }
  RetrievalMetrics m;
  if (Status st = ScoreLists(labels, ranked, relevant, m); !st.ok()) return st;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      m.same_label_pairs += groups[i] != groups[j] && labels[i] == labels[j];
    }
  }
  for (const auto& [i, j] : similar) {
    ++m.verdict_pairs;
    m.verdict_same_label += labels[i] == labels[j];
  }
  ScoreVerdict(m);
  return m;
}

}  // namespace motiondb
