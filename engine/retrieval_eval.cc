#include "engine/retrieval_eval.h"

#include <regex>

#include "engine/ranking.h"

namespace motiondb {

Result<RetrievalMetrics> ScoreRetrieval(
    std::span<const std::string> labels, const std::vector<std::vector<std::size_t>>& ranked,
    const std::vector<std::pair<std::size_t, std::size_t>>& similar_pairs) {
  const std::size_t n = labels.size();
  if (ranked.size() != n) {
    return InvalidArgument("ranked lists (" + std::to_string(ranked.size()) + ") and labels (" +
                           std::to_string(n) + ") differ in number");
  }
  RetrievalMetrics m;
  double p5 = 0, ap_sum = 0, top1 = 0;
  for (std::size_t q = 0; q < n; ++q) {
    int relevant_total = 0;
    for (std::size_t j = 0; j < n; ++j) relevant_total += j != q && labels[j] == labels[q];
    for (std::size_t r : ranked[q]) {
      if (r >= n) return InvalidArgument("ranked index out of range");
    }
    if (relevant_total == 0) continue;
    ++m.queries;
    int hits = 0, hits5 = 0;
    double ap = 0;
    for (std::size_t pos = 0; pos < ranked[q].size(); ++pos) {
      if (labels[ranked[q][pos]] != labels[q]) continue;
      ++hits;
      if (pos < 5) ++hits5;
      if (pos == 0) top1 += 1;
      ap += static_cast<double>(hits) / (pos + 1);
    }
    p5 += hits5 / 5.0;
    ap_sum += ap / relevant_total;
  }
  if (m.queries > 0) {
    m.precision_at_5 = p5 / m.queries;
    m.mean_average_precision = ap_sum / m.queries;
    m.top1 = top1 / m.queries;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) m.same_label_pairs += labels[i] == labels[j];
  }
  for (const auto& [i, j] : similar_pairs) {
    if (i >= n || j >= n) return InvalidArgument("similar pair index out of range");
    ++m.verdict_pairs;
    m.verdict_same_label += labels[i] == labels[j];
  }
  if (m.verdict_pairs)
    m.verdict_precision = static_cast<double>(m.verdict_same_label) / m.verdict_pairs;
  if (m.same_label_pairs) {
    m.verdict_recall = static_cast<double>(m.verdict_same_label) / m.same_label_pairs;
  }
  return m;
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

}  // namespace motiondb
