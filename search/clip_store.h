// What FindSimilar's answer needs of every clip in a candidate index (ann_index.h), kept in
// memory so that a large library's query does not read the results from the database: the
// ClipInfo fields the response returns and the fields Compare reads of the signature
// (CompareSide: joint names, canonical mapping, the major group).
//
// Data-oriented: one fixed 72-byte record per label, the names in one byte arena, and the
// values many clips share interned once (a "rig": skeleton id, joint and channel counts, joint
// names, canonical names and rig name; a tag set; a major group's joint list). On a library of
// synthetic clips drawn from 110 templates that is ~72 bytes + the name per clip.
//
// Entries are addressed by the candidate index's labels. Not thread-safe by itself: the owner
// edits it under its exclusive lock and reads under its shared lock. A replaced entry's name
// bytes stay in the arena until the store is saved and loaded again.
#pragma once

#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "engine/similarity.h"
#include "engine/status.h"
#include "search/similar_filter.h"
#include "storage/repository.h"

namespace motiondb::search {

class ClipStore {
 public:
  // Sets (or replaces) the entry of `label` from a stored clip and its signature.
  void Put(std::uint32_t label, const StoredClip& clip);
  // Forgets `label` (nothing when it has none).
  void Remove(std::uint32_t label);
  // Room for `labels` entries and `name_bytes` of names, so that filling a million entries
  // does not double the buffers (and briefly hold both copies) on the way.
  void Reserve(std::size_t labels, std::size_t name_bytes) {
    entries_.reserve(labels);
    names_.reserve(name_bytes);
  }
  bool Has(std::uint32_t label) const {
    return label < entries_.size() && entries_[label].rig != kNone;
  }

  // The entry's ClipInfo, as the repository returned it. Requires Has(label).
  ClipInfo Info(std::uint32_t label) const;
  // What Compare reads of the entry's signature; views into this store. Requires Has(label).
  CompareSide Side(std::uint32_t label) const;
  // A Signature holding what FindSimilar reads of a query besides its features (joint names,
  // mapping, the major group as the only cluster); features and everything else left empty.
  // Requires Has(label).
  Signature QuerySignature(std::uint32_t label) const;

  // Whether the entry passes `filter` (its tags and provenance). Requires Has(label).
  bool Matches(std::uint32_t label, const SimilarFilter& filter) const {
    const Entry& e = entries_[label];
    const bool derived = e.provenance != kNone && !provenances_[e.provenance].parent_ids.empty();
    return filter.Matches(tags_[e.tags], derived);
  }

  std::size_t size() const { return live_; }
  // Bytes held (records, arena, interned values), for the memory figures.
  std::size_t bytes() const;

  // Writes the whole store, and reads one back (kInvalidArgument when damaged or of another
  // format). The records and names stream straight into their buffers: no second copy of the
  // ~120 MB a million clips take.
  Status Write(std::ostream& out) const;
  // With room for `room` entries, and their names at the mean length over the `labels` the
  // file was written for, allocated at once, so the clips that come later do not grow the
  // buffers: growing one holds two copies for a moment, and a buffer below malloc's mmap
  // threshold stays resident after it is freed.
  static Result<ClipStore> Read(std::istream& in, std::size_t labels = 0, std::size_t room = 0);

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  struct Rig {
    std::string skeleton_id;
    int joints = 0;
    int channels = 0;
    std::vector<std::string> joint_names;
    std::vector<std::string> canonical;
    std::string rig;
  };
  struct Major {
    bool has_major = false;
    std::vector<int> joints;
  };
  // 72 bytes: what differs from clip to clip.
  struct Entry {
    std::uint32_t rig = kNone;  // kNone: no entry
    std::uint32_t tags = 0;
    std::uint32_t major = 0;
    std::uint32_t provenance = kNone;  // kNone: none
    std::uint32_t name_offset = 0;
    std::uint32_t name_size = 0;
    std::int32_t frames = 0;
    std::int32_t reader_version = 0;
    double frame_time = 0;
    std::int64_t created_unix_ms = 0;
    std::int64_t byte_size = 0;
    double major_energy = 0;
    double major_stddev = 0;
  };
  static_assert(sizeof(Entry) == 72);

  std::uint32_t InternRig(const ClipInfo& info, const Signature& sig);
  std::uint32_t InternTags(const Tags& tags);
  std::uint32_t InternMajor(const Signature& sig);
  void Reindex();              // rebuilds the intern maps from the tables (after Read)
  std::string Tables() const;  // rigs, tags, majors, provenances
  Status ReadTables(std::string_view in);

  std::vector<Entry> entries_;  // by label
  std::string names_;           // every entry's name, back to back
  std::vector<Rig> rigs_;
  std::vector<Tags> tags_;
  std::vector<Major> majors_;
  std::vector<Provenance> provenances_;  // not shared: few clips have one
  std::unordered_map<std::string, std::uint32_t> rig_ids_, tag_ids_, major_ids_;  // by bytes
  std::size_t live_ = 0;
};

}  // namespace motiondb::search
