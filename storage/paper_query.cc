#include "storage/paper_query.h"

#include <algorithm>
#include <cmath>

namespace motiondb {

namespace {

std::string JoinSorted(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  std::string key;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) key += '\n';
    key += names[i];
  }
  return key;
}

}  // namespace

std::string MajorNameKey(const Signature& s) {
  std::vector<std::string> names;
  if (s.grouping.clusters.empty()) return {};
  for (int j : s.grouping.clusters.front().joints) {
    if (j >= 0 && j < static_cast<int>(s.joint_names.size())) names.push_back(s.joint_names[j]);
  }
  return JoinSorted(std::move(names));
}

std::string MajorCanonicalKey(const Signature& s) {
  std::vector<std::string> names;
  if (s.grouping.clusters.empty()) return {};
  for (int j : s.grouping.clusters.front().joints) {
    if (j < 0 || j >= static_cast<int>(s.mapping.canonical.size()) ||
        s.mapping.canonical[j].empty()) {
      return {};
    }
    names.push_back(s.mapping.canonical[j]);
  }
  return JoinSorted(std::move(names));
}

std::string PaperRangeSql(MajorMatch match, std::string_view placeholder) {
  const std::string p(placeholder);
  return "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
         "JOIN clips c ON c.id = m.clip_id WHERE m.settings = " +
         p + "1 AND m." + (match == MajorMatch::kNames ? "major_key" : "canonical_key") + " = " +
         p + "2 AND m.ec BETWEEN " + p + "3 AND " + p + "4";
}

Result<PaperQuery> PlanPaperQuery(const Signature& query, MajorMatch match,
                                  std::optional<int> limit) {
  if (limit && *limit < 0) return InvalidArgument("limit must be >= 0");
  if (query.grouping.clusters.empty() || query.grouping.clusters.front().joints.empty()) {
    return InvalidArgument("query signature has no major group");
  }
  const Cluster& major = query.grouping.clusters.front();
  PaperQuery q;
  q.ec = major.energy;
  q.sigma = major.stddev;
  if (!std::isfinite(q.ec) || !std::isfinite(q.sigma) || q.sigma < 0) {
    return InvalidArgument("query signature's major group energy or spread is not finite");
  }
  q.limit = limit;
  if (limit != 0) {  // nullopt or positive
    q.key = match == MajorMatch::kNames ? MajorNameKey(query) : MajorCanonicalKey(query);
  }
  return q;
}

std::optional<double> PaperQuery::Delta(double other_ec, double other_sigma) const {
  const double delta = std::fabs(other_ec - ec);
  if (delta <= std::min(sigma, other_sigma)) return delta;
  return std::nullopt;
}

bool PaperQuery::Keep(std::string clip_id, std::string name, double other_ec, double other_sigma,
                      std::vector<PaperCandidate>& out) const {
  const std::optional<double> delta = Delta(other_ec, other_sigma);
  if (delta) out.push_back({std::move(clip_id), std::move(name), *delta});
  return delta.has_value();
}

void PaperQuery::Finish(std::vector<PaperCandidate>& candidates) const {
  std::sort(
      candidates.begin(), candidates.end(), [](const PaperCandidate& a, const PaperCandidate& b) {
        return a.delta_energy != b.delta_energy ? a.delta_energy < b.delta_energy : a.id < b.id;
      });
  if (limit && candidates.size() > static_cast<std::size_t>(*limit)) {
    candidates.resize(*limit);
  }
}

}  // namespace motiondb
