#include "server/paper_index.h"

#include <algorithm>
#include <cmath>

namespace motiondb::server {

std::uint32_t PaperIndex::Intern(const std::string& key) {
  auto [it, added] = key_ids_.emplace(key, static_cast<std::uint32_t>(key_ids_.size()));
  if (added) {
    by_name_.emplace_back();
    by_canonical_.emplace_back();
  }
  return it->second;
}

void PaperIndex::Insert(List& list, double ec, double sigma, std::uint32_t label) {
  const Item v{ec, sigma, label};
  list.insert(std::lower_bound(list.begin(), list.end(), v), v);
}

void PaperIndex::Erase(List& list, double ec, std::uint32_t label) {
  const Item v{ec, 0, label};
  auto it = std::lower_bound(list.begin(), list.end(), v);
  if (it != list.end() && it->ec == ec && it->label == label) list.erase(it);
}

void PaperIndex::Put(std::uint32_t label, const MajorRow& row) {
  Remove(label);
  if (entries_.size() <= label) entries_.resize(std::size_t{label} + 1);
  Entry& e = entries_[label];
  e.ec = row.ec;
  e.sigma = row.sigma;
  e.name_key = Intern(row.major_key);
  Insert(by_name_[e.name_key], e.ec, e.sigma, label);
  if (!row.canonical_key.empty()) {
    e.canonical_key = Intern(row.canonical_key);
    Insert(by_canonical_[e.canonical_key], e.ec, e.sigma, label);
  }
  ++live_;
}

void PaperIndex::Remove(std::uint32_t label) {
  if (label >= entries_.size() || entries_[label].name_key == kNone) return;
  Entry& e = entries_[label];
  Erase(by_name_[e.name_key], e.ec, label);
  if (e.canonical_key != kNone) Erase(by_canonical_[e.canonical_key], e.ec, label);
  e = Entry{};
  --live_;
}

std::vector<PaperIndex::Match> PaperIndex::Top(MajorMatch match, const std::string& key, double ec,
                                               double sigma, int limit) const {
  std::vector<Match> out;
  auto id = key_ids_.find(key);
  if (id == key_ids_.end() || limit <= 0) return out;
  const List& list = (match == MajorMatch::kNames ? by_name_ : by_canonical_)[id->second];
  const auto from = std::lower_bound(list.begin(), list.end(), Item{ec, 0, 0});
  auto accept = [&](const Item& v) {
    const double delta = std::fabs(v.ec - ec);
    if (delta > std::min(sigma, v.sigma)) return false;
    out.push_back({v.label, delta});
    return true;
  };
  // Upwards: EC in [ec, ec + sigma], nearest first.
  int taken = 0;
  for (auto it = from; it != list.end() && it->ec <= ec + sigma && taken < limit; ++it) {
    taken += accept(*it) ? 1 : 0;
  }
  // Downwards: EC in [ec - sigma, ec), nearest first.
  taken = 0;
  for (auto it = from; it != list.begin() && taken < limit;) {
    --it;
    if (it->ec < ec - sigma) break;
    taken += accept(*it) ? 1 : 0;
  }
  return out;
}

}  // namespace motiondb::server
