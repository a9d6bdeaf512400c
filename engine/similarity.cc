#include "engine/similarity.h"

#include <algorithm>
#include <cmath>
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

using Keys = std::vector<std::string_view>;  // sorted, unique

Keys SortedUnique(std::span<const std::string> v) {
  Keys out(v.begin(), v.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool Has(const Keys& keys, std::string_view k) {
  return std::binary_search(keys.begin(), keys.end(), k);
}

// The keys of the major joints that are in `shared`, sorted and unique.
Keys MajorKeys(const CompareSide& s, std::span<const std::string> keys, const Keys& shared) {
  Keys out;
  for (int j : s.major_joints) {
    if (Has(shared, keys[j])) out.push_back(keys[j]);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// CompareSides of two sides whose joint names are the same sequence (one rig, the common case
// in a library): matched by name, every named joint shared, so only the major sets' names and
// the energies decide. The general path gives the same Comparison, with more sorting.
Comparison CompareSameNames(const CompareSide& a, const CompareSide& b, SimilarityRule rule) {
  Comparison c;
  c.mapping = "name";
  for (const std::string& n : a.joint_names) {
    if (n.empty()) c.unmatched_joints.push_back("a:");
  }
  for (const std::string& n : b.joint_names) {
    if (n.empty()) c.unmatched_joints.push_back("b:");
  }
  c.delta_energy = std::abs(a.major_energy - b.major_energy);
  const bool close = c.delta_energy <= std::min(a.major_stddev, b.major_stddev);
  if (rule == SimilarityRule::kCardinality) {
    c.similar = close && a.major_joints.size() == b.major_joints.size();
    return c;
  }
  auto major_names = [](const CompareSide& s) {
    Keys out;
    for (int j : s.major_joints) {
      if (!s.joint_names[j].empty()) out.push_back(s.joint_names[j]);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };
  const Keys major_a = major_names(a);
  c.similar = close && !major_a.empty() && major_a == major_names(b);
  return c;
}

}  // namespace

CompareSide SideOf(const Signature& s) {
  CompareSide side;
  side.joint_names = s.joint_names;
  side.canonical = s.mapping.canonical;
  side.rig = s.mapping.rig;
  side.has_major = !s.grouping.clusters.empty() && s.HasMotion();  // a still clip has none
  if (side.has_major) {
    const Cluster& m = s.grouping.major();
    side.major_joints = m.joints;
    side.major_energy = m.energy;
    side.major_stddev = m.stddev;
  }
  return side;
}

Comparison Compare(const Signature& a, const Signature& b, SimilarityRule rule) {
  Comparison c = CompareSides(SideOf(a), SideOf(b), rule);
  c.distance = SignatureDistance(a, b);
  return c;
}

// Sorted vectors of views instead of std::set<std::string>: the same sets, no string copies.
Comparison CompareSides(const CompareSide& a, const CompareSide& b, SimilarityRule rule) {
  Comparison c;
  if (!a.has_major || !b.has_major) return c;
  if (std::equal(a.joint_names.begin(), a.joint_names.end(), b.joint_names.begin(),
                 b.joint_names.end())) {
    return CompareSameNames(a, b, rule);
  }

  // Same rig family (at least half of the smaller skeleton's names shared): match by name.
  const Keys names_b = SortedUnique(b.joint_names);
  std::size_t shared_names = 0;
  for (const std::string& n : a.joint_names) shared_names += Has(names_b, n) ? 1 : 0;
  const std::size_t smaller = std::min(a.joint_names.size(), b.joint_names.size());
  const bool by_name = shared_names > 0 && 2 * shared_names >= smaller;
  c.cross_rig = !by_name;
  if (by_name) {
    c.mapping = "name";
  } else {
    c.mapping.reserve(12 + a.rig.size() + b.rig.size());
    c.mapping.append("canonical:").append(a.rig).append("->").append(b.rig);
  }

  const std::span<const std::string> ka = by_name ? a.joint_names : a.canonical;
  const std::span<const std::string> kb = by_name ? b.joint_names : b.canonical;
  const Keys set_b = by_name ? names_b : SortedUnique(kb);
  Keys shared;
  for (std::string_view key : SortedUnique(ka)) {
    if (!key.empty() && Has(set_b, key)) shared.push_back(key);
  }
  for (std::size_t i = 0; i < ka.size(); ++i) {
    if (!Has(shared, ka[i])) c.unmatched_joints.push_back("a:" + a.joint_names[i]);
  }
  for (std::size_t i = 0; i < kb.size(); ++i) {
    if (!Has(shared, kb[i])) c.unmatched_joints.push_back("b:" + b.joint_names[i]);
  }

  c.delta_energy = std::abs(a.major_energy - b.major_energy);
  const bool close = c.delta_energy <= std::min(a.major_stddev, b.major_stddev);
  if (rule == SimilarityRule::kCardinality) {
    c.similar = close && a.major_joints.size() == b.major_joints.size();
  } else {
    const Keys major_a = MajorKeys(a, ka, shared);
    const Keys major_b = MajorKeys(b, kb, shared);
    c.similar = close && !major_a.empty() && major_a == major_b;
  }
  return c;
}

double SignatureDistance(const Signature& a, const Signature& b) {
  return FusedDistance(a.features, b.features, DefaultRankingScales());
}

}  // namespace motiondb
