#include "search/paper_index.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/raw_bytes.h"

namespace motiondb::search {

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

namespace {
constexpr std::uint32_t kMagic = 0x52505041;  // "APPR"
constexpr std::uint32_t kFormat = 1;
}  // namespace

void PaperIndex::Write(std::ostream& out) const {
  std::string head;
  raw::Put(head, kMagic);
  raw::Put(head, kFormat);
  std::vector<const std::string*> keys(key_ids_.size());
  for (const auto& [key, id] : key_ids_) keys[id] = &key;
  raw::Put(head, static_cast<std::uint64_t>(keys.size()));
  for (const std::string* k : keys) {
    raw::Put(head, static_cast<std::uint32_t>(k->size()));
    head += *k;
  }
  raw::Put(head, static_cast<std::uint64_t>(entries_.size()));
  out.write(head.data(), static_cast<std::streamsize>(head.size()));
  out.write(reinterpret_cast<const char*>(entries_.data()),
            static_cast<std::streamsize>(entries_.size() * sizeof(Entry)));
}

Result<PaperIndex> PaperIndex::Deserialize(std::string_view in, std::size_t room) {
  std::uint32_t magic = 0, format = 0;
  std::uint64_t n = 0;
  if (!raw::Get(in, magic) || magic != kMagic || !raw::Get(in, format) || format != kFormat ||
      !raw::Get(in, n) || n > in.size() / 4) {
    return InvalidArgument("paper rows: not of this format");
  }
  PaperIndex p;
  for (std::uint64_t i = 0; i < n; ++i) {
    std::uint32_t size = 0;
    if (!raw::Get(in, size) || in.size() < size) return InvalidArgument("paper rows: truncated");
    if (p.Intern(std::string(in.substr(0, size))) != i) {
      return InvalidArgument("paper rows: a key twice");
    }
    in.remove_prefix(size);
  }
  if (!raw::Get(in, n) || in.size() != n * sizeof(Entry)) {
    return InvalidArgument("paper rows: truncated entries");
  }
  p.entries_.reserve(std::max<std::size_t>(room, n));
  p.entries_.resize(n);
  std::memcpy(p.entries_.data(), in.data(), in.size());
  const std::size_t keys = p.key_ids_.size();
  for (std::uint32_t label = 0; label < p.entries_.size(); ++label) {
    const Entry& e = p.entries_[label];
    if (e.name_key == kNone) continue;
    if (e.name_key >= keys || (e.canonical_key != kNone && e.canonical_key >= keys)) {
      return InvalidArgument("paper rows: a key id out of range");
    }
    p.by_name_[e.name_key].push_back({e.ec, e.sigma, label});
    if (e.canonical_key != kNone)
      p.by_canonical_[e.canonical_key].push_back({e.ec, e.sigma, label});
    ++p.live_;
  }
  // One sort per list instead of a sorted insert per entry.
  for (List& l : p.by_name_) std::sort(l.begin(), l.end());
  for (List& l : p.by_canonical_) std::sort(l.begin(), l.end());
  return p;
}

}  // namespace motiondb::search
