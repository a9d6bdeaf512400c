#include "engine/similarity.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "engine/ranking.h"

namespace motiondb {

const char* SimilarityRuleName(SimilarityRule r) {
  switch (r) {
    case SimilarityRule::kJoints:
      return "joints";
    case SimilarityRule::kCardinality:
      return "cardinality";
  }
  return "?";
}

namespace {

// The key each joint is matched by: its name, or its canonical name ("" = cannot match).
std::vector<std::string> Keys(const Signature& s, bool by_name) {
  return by_name ? s.joint_names : s.mapping.canonical;
}

std::set<std::string> MajorKeys(const Signature& s, const std::vector<std::string>& keys,
                                const std::set<std::string>& shared) {
  std::set<std::string> out;
  if (s.grouping.clusters.empty()) return out;
  for (int j : s.grouping.major().joints) {
    if (shared.count(keys[j])) out.insert(keys[j]);
  }
  return out;
}

}  // namespace

Comparison Compare(const Signature& a, const Signature& b, SimilarityRule rule) {
  Comparison c;
  c.distance = SignatureDistance(a, b);
  if (a.grouping.clusters.empty() || b.grouping.clusters.empty()) return c;

  // Same rig family (at least half of the smaller skeleton's names shared): match by name.
  const std::set<std::string> names_b(b.joint_names.begin(), b.joint_names.end());
  std::size_t shared_names = 0;
  for (const std::string& n : a.joint_names) shared_names += names_b.count(n);
  const std::size_t smaller = std::min(a.joint_names.size(), b.joint_names.size());
  const bool by_name = shared_names > 0 && 2 * shared_names >= smaller;
  c.cross_rig = !by_name;
  c.mapping = by_name ? "name" : "canonical:" + a.mapping.rig + "->" + b.mapping.rig;

  const std::vector<std::string> ka = Keys(a, by_name);
  const std::vector<std::string> kb = Keys(b, by_name);
  const std::set<std::string> set_a(ka.begin(), ka.end());
  const std::set<std::string> set_b(kb.begin(), kb.end());
  std::set<std::string> shared;
  for (const std::string& k : set_a) {
    if (!k.empty() && set_b.count(k)) shared.insert(k);
  }
  for (std::size_t i = 0; i < ka.size(); ++i) {
    if (!shared.count(ka[i])) c.unmatched_joints.push_back("a:" + a.joint_names[i]);
  }
  for (std::size_t i = 0; i < kb.size(); ++i) {
    if (!shared.count(kb[i])) c.unmatched_joints.push_back("b:" + b.joint_names[i]);
  }

  const Cluster& ma = a.grouping.major();
  const Cluster& mb = b.grouping.major();
  c.delta_energy = std::abs(ma.energy - mb.energy);
  const bool close = c.delta_energy <= std::min(ma.stddev, mb.stddev);
  if (rule == SimilarityRule::kCardinality) {
    c.similar = close && ma.joints.size() == mb.joints.size();
  } else {
    const std::set<std::string> major_a = MajorKeys(a, ka, shared);
    const std::set<std::string> major_b = MajorKeys(b, kb, shared);
    c.similar = close && !major_a.empty() && major_a == major_b;
  }
  return c;
}

double SignatureDistance(const Signature& a, const Signature& b) {
  return FusedDistance(a.features, b.features, DefaultRankingScales());
}

}  // namespace motiondb
