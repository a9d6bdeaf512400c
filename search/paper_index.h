// The paper criterion (docs/method.md §4: same major set, |EC difference| within both spreads)
// answered from memory for the candidate index (ann_index.h): every indexed clip's major-set
// keys (by joint name and by canonical name) and its major group's EC and spread, with one list
// per key sorted by EC. Top() walks outwards from the query's EC as
// Repository::FindPaperSimilarTop walks the clip_major B-tree, without reading a row.
//
// Entries are addressed by the candidate index's labels (dense small integers). Memory: ~72
// bytes a clip (the entry, one place in each of two lists) plus one copy of each distinct key.
//
// Not thread-safe by itself: the owner (AnnIndex) edits it under its exclusive lock and reads
// it under its shared lock.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb::search {

class PaperIndex {
 public:
  // Sets (or replaces) the row of `label`. The row's clip_id is not used.
  void Put(std::uint32_t label, const MajorRow& row);
  // Forgets `label` (nothing when it has no row).
  void Remove(std::uint32_t label);

  struct Match {
    std::uint32_t label;
    double delta_energy;  // |EC_query - EC_candidate|
  };
  // Labels whose key (by `match`) equals `key` and |EC - ec| <= min(sigma, their sigma): on
  // each side of `ec` at most `limit` of them, the nearest in EC (the caller sorts the union
  // by delta_energy and the clip id, and keeps `limit`, as FindPaperSimilarTop does).
  std::vector<Match> Top(MajorMatch match, const std::string& key, double ec, double sigma,
                         int limit) const;

  std::size_t size() const { return live_; }

  // Writes every entry and key (the sorted lists are rebuilt from them), and reads the index
  // back from those bytes: kInvalidArgument when damaged or of another format.
  void Write(std::ostream& out) const;
  // With room for `room` entries allocated at once (ClipStore::Read says why).
  static Result<PaperIndex> Deserialize(std::string_view bytes, std::size_t room = 0);

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  struct Entry {
    std::uint32_t name_key = kNone;  // kNone: no row
    std::uint32_t canonical_key = kNone;
    double ec = 0;
    double sigma = 0;
  };
  // The spread rides along with the EC so that Top's walk over a large major set reads one
  // contiguous array instead of one entry per candidate.
  struct Item {
    double ec;
    double sigma;
    std::uint32_t label;
    bool operator<(const Item& o) const { return ec != o.ec ? ec < o.ec : label < o.label; }
  };
  using List = std::vector<Item>;  // sorted by (ec, label)

  std::uint32_t Intern(const std::string& key);
  static void Insert(List& list, double ec, double sigma, std::uint32_t label);
  static void Erase(List& list, double ec, std::uint32_t label);

  std::vector<Entry> entries_;  // by label
  std::unordered_map<std::string, std::uint32_t> key_ids_;
  std::vector<List> by_name_;       // by key id
  std::vector<List> by_canonical_;  // by key id
  std::size_t live_ = 0;
};

}  // namespace motiondb::search
