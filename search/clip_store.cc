#include "search/clip_store.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "engine/raw_bytes.h"

namespace motiondb::search {

namespace {

constexpr std::uint32_t kMagic = 0x53504c43;  // "CLPS"
constexpr std::uint32_t kFormat = 1;

using raw::Get;
using raw::Put;

void PutStr(std::string& out, std::string_view s) {
  raw::Put(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}

bool GetStr(std::string_view& in, std::string& s) {
  std::uint32_t n = 0;
  if (!Get(in, n) || in.size() < n) return false;
  s.assign(in.substr(0, n));
  in.remove_prefix(n);
  return true;
}

void PutStrs(std::string& out, const std::vector<std::string>& v) {
  raw::Put(out, static_cast<std::uint32_t>(v.size()));
  for (const std::string& s : v) PutStr(out, s);
}

bool GetStrs(std::string_view& in, std::vector<std::string>& v) {
  std::uint32_t n = 0;
  if (!Get(in, n) || n > in.size() / 4) return false;
  v.resize(n);
  for (std::string& s : v) {
    if (!GetStr(in, s)) return false;
  }
  return true;
}

void PutTags(std::string& out, const Tags& tags) {
  raw::Put(out, static_cast<std::uint32_t>(tags.size()));
  for (const auto& [k, v] : tags) {
    PutStr(out, k);
    PutStr(out, v);
  }
}

bool GetTags(std::string_view& in, Tags& tags) {
  std::uint32_t n = 0;
  if (!Get(in, n) || n > in.size() / 8) return false;
  tags.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    std::string k, v;
    if (!GetStr(in, k) || !GetStr(in, v)) return false;
    tags.emplace(std::move(k), std::move(v));
  }
  return true;
}

void PutInts(std::string& out, const std::vector<int>& v) {
  raw::Put(out, static_cast<std::uint32_t>(v.size()));
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(int));
}

bool GetInts(std::string_view& in, std::vector<int>& v) {
  std::uint32_t n = 0;
  if (!Get(in, n) || n > in.size() / sizeof(int)) return false;
  v.resize(n);
  std::memcpy(v.data(), in.data(), n * sizeof(int));
  in.remove_prefix(n * sizeof(int));
  return true;
}

}  // namespace

std::uint32_t ClipStore::InternRig(const ClipInfo& info, const Signature& sig) {
  std::string key;
  PutStr(key, info.skeleton_id);
  raw::Put(key, info.joints);
  raw::Put(key, info.channels);
  PutStrs(key, sig.joint_names);
  PutStrs(key, sig.mapping.canonical);
  PutStr(key, sig.mapping.rig);
  auto [it, inserted] = rig_ids_.emplace(std::move(key), static_cast<std::uint32_t>(rigs_.size()));
  if (inserted) {
    rigs_.push_back({info.skeleton_id, info.joints, info.channels, sig.joint_names,
                     sig.mapping.canonical, sig.mapping.rig});
  }
  return it->second;
}

std::uint32_t ClipStore::InternTags(const Tags& tags) {
  std::string key;
  PutTags(key, tags);
  auto [it, inserted] = tag_ids_.emplace(std::move(key), static_cast<std::uint32_t>(tags_.size()));
  if (inserted) tags_.push_back(tags);
  return it->second;
}

std::uint32_t ClipStore::InternMajor(const Signature& sig) {
  Major m;
  m.has_major = !sig.grouping.clusters.empty();
  if (m.has_major) m.joints = sig.grouping.major().joints;
  std::string key(1, m.has_major ? '1' : '0');
  PutInts(key, m.joints);
  auto [it, inserted] =
      major_ids_.emplace(std::move(key), static_cast<std::uint32_t>(majors_.size()));
  if (inserted) majors_.push_back(std::move(m));
  return it->second;
}

void ClipStore::Put(std::uint32_t label, const StoredClip& clip) {
  const ClipInfo& info = clip.info;
  const Signature& sig = clip.signature;
  if (label >= entries_.size()) entries_.resize(std::size_t{label} + 1);
  Entry& e = entries_[label];
  const bool was_live = e.rig != kNone;
  // The arena is addressed by 32 bits; past 4 GB of names an entry is not kept (the caller
  // reads such a clip from the database).
  if (names_.size() + info.name.size() > std::numeric_limits<std::uint32_t>::max()) {
    Remove(label);
    return;
  }
  e.rig = InternRig(info, sig);
  e.tags = InternTags(info.tags);
  e.major = InternMajor(sig);
  e.provenance = kNone;
  if (info.provenance) {
    e.provenance = static_cast<std::uint32_t>(provenances_.size());
    provenances_.push_back(*info.provenance);
  }
  e.name_offset = static_cast<std::uint32_t>(names_.size());
  e.name_size = static_cast<std::uint32_t>(info.name.size());
  names_ += info.name;
  e.frames = info.frames;
  e.reader_version = info.reader_version;
  e.frame_time = info.frame_time;
  e.created_unix_ms = info.created_unix_ms;
  e.byte_size = info.byte_size;
  e.major_energy = 0;
  e.major_stddev = 0;
  if (!sig.grouping.clusters.empty()) {
    e.major_energy = sig.grouping.major().energy;
    e.major_stddev = sig.grouping.major().stddev;
  }
  if (!was_live) ++live_;
}

void ClipStore::Remove(std::uint32_t label) {
  if (!Has(label)) return;
  entries_[label] = Entry{};
  --live_;
}

ClipInfo ClipStore::Info(std::uint32_t label) const {
  const Entry& e = entries_[label];
  const Rig& rig = rigs_[e.rig];
  ClipInfo info;
  info.name.assign(names_, e.name_offset, e.name_size);
  info.tags = tags_[e.tags];
  info.frames = e.frames;
  info.frame_time = e.frame_time;
  info.joints = rig.joints;
  info.channels = rig.channels;
  info.skeleton_id = rig.skeleton_id;
  info.created_unix_ms = e.created_unix_ms;
  info.byte_size = e.byte_size;
  if (e.provenance != kNone) info.provenance = provenances_[e.provenance];
  info.reader_version = e.reader_version;
  return info;
}

CompareSide ClipStore::Side(std::uint32_t label) const {
  const Entry& e = entries_[label];
  const Rig& rig = rigs_[e.rig];
  const Major& major = majors_[e.major];
  CompareSide side;
  side.joint_names = rig.joint_names;
  side.canonical = rig.canonical;
  side.rig = rig.rig;
  side.has_major = major.has_major;
  side.major_joints = major.joints;
  side.major_energy = e.major_energy;
  side.major_stddev = e.major_stddev;
  return side;
}

Signature ClipStore::QuerySignature(std::uint32_t label) const {
  const Entry& e = entries_[label];
  const Rig& rig = rigs_[e.rig];
  const Major& major = majors_[e.major];
  Signature s;
  s.joint_names = rig.joint_names;
  s.mapping.canonical = rig.canonical;
  s.mapping.rig = rig.rig;
  if (major.has_major) {
    s.grouping.clusters.push_back({major.joints, e.major_energy, e.major_stddev});
  }
  return s;
}

std::size_t ClipStore::bytes() const {
  std::size_t n = entries_.capacity() * sizeof(Entry) + names_.capacity();
  for (const Rig& r : rigs_) {
    n += sizeof r + r.skeleton_id.size() + r.rig.size();
    for (const auto& s : r.joint_names) n += sizeof s + s.size();
    for (const auto& s : r.canonical) n += sizeof s + s.size();
  }
  for (const Tags& t : tags_) {
    for (const auto& [k, v] : t) n += 96 + k.size() + v.size();  // a map node, roughly
  }
  for (const Major& m : majors_) n += sizeof m + m.joints.size() * sizeof(int);
  for (const Provenance& p : provenances_) {
    n += sizeof p + p.parameters_json.size() + p.parent_ids.size() * 96;
  }
  return n;
}

std::string ClipStore::Tables() const {
  std::string out;
  raw::Put(out, static_cast<std::uint64_t>(rigs_.size()));
  for (const Rig& r : rigs_) {
    PutStr(out, r.skeleton_id);
    raw::Put(out, r.joints);
    raw::Put(out, r.channels);
    PutStrs(out, r.joint_names);
    PutStrs(out, r.canonical);
    PutStr(out, r.rig);
  }
  raw::Put(out, static_cast<std::uint64_t>(tags_.size()));
  for (const Tags& t : tags_) PutTags(out, t);
  raw::Put(out, static_cast<std::uint64_t>(majors_.size()));
  for (const Major& m : majors_) {
    raw::Put(out, static_cast<std::uint8_t>(m.has_major));
    PutInts(out, m.joints);
  }
  raw::Put(out, static_cast<std::uint64_t>(provenances_.size()));
  for (const Provenance& p : provenances_) {
    PutStrs(out, p.parent_ids);
    PutStr(out, p.parameters_json);
  }
  return out;
}

Status ClipStore::ReadTables(std::string_view in) {
  auto bad = [](const char* what) { return InvalidArgument(std::string("clip store: ") + what); };
  std::uint64_t n = 0;
  if (!Get(in, n) || n > in.size()) return bad("truncated rigs");
  rigs_.resize(n);
  for (Rig& r : rigs_) {
    if (!GetStr(in, r.skeleton_id) || !Get(in, r.joints) || !Get(in, r.channels) ||
        !GetStrs(in, r.joint_names) || !GetStrs(in, r.canonical) || !GetStr(in, r.rig) ||
        r.canonical.size() != r.joint_names.size()) {
      return bad("damaged rig");
    }
  }
  if (!Get(in, n) || n > in.size()) return bad("truncated tags");
  tags_.resize(n);
  for (Tags& t : tags_) {
    if (!GetTags(in, t)) return bad("damaged tags");
  }
  if (!Get(in, n) || n > in.size()) return bad("truncated major groups");
  majors_.resize(n);
  for (Major& m : majors_) {
    std::uint8_t has = 0;
    if (!Get(in, has) || has > 1 || !GetInts(in, m.joints)) return bad("damaged major group");
    m.has_major = has == 1;
  }
  if (!Get(in, n) || n > in.size()) return bad("truncated provenances");
  provenances_.resize(n);
  for (Provenance& p : provenances_) {
    if (!GetStrs(in, p.parent_ids) || !GetStr(in, p.parameters_json)) {
      return bad("damaged provenance");
    }
  }
  if (!in.empty()) return bad("trailing bytes after the tables");
  return Status::Ok();
}

Status ClipStore::Write(std::ostream& out) const {
  std::string head;
  raw::Put(head, kMagic);
  raw::Put(head, kFormat);
  raw::Put(head, static_cast<std::uint64_t>(sizeof(Entry)));
  const std::string tables = Tables();
  raw::Put(head, static_cast<std::uint64_t>(tables.size()));
  out.write(head.data(), static_cast<std::streamsize>(head.size()));
  out.write(tables.data(), static_cast<std::streamsize>(tables.size()));
  head.clear();
  raw::Put(head, static_cast<std::uint64_t>(names_.size()));
  out.write(head.data(), static_cast<std::streamsize>(head.size()));
  out.write(names_.data(), static_cast<std::streamsize>(names_.size()));
  head.clear();
  raw::Put(head, static_cast<std::uint64_t>(entries_.size()));
  out.write(head.data(), static_cast<std::streamsize>(head.size()));
  out.write(reinterpret_cast<const char*>(entries_.data()),
            static_cast<std::streamsize>(entries_.size() * sizeof(Entry)));
  if (!out) return Unavailable("writing the clip store failed");
  return Status::Ok();
}

Result<ClipStore> ClipStore::Read(std::istream& in, std::size_t labels, std::size_t room) {
  auto bad = [](const char* what) { return InvalidArgument(std::string("clip store: ") + what); };
  auto get = [&in](auto& v) {
    in.read(reinterpret_cast<char*>(&v), sizeof v);
    return static_cast<bool>(in);
  };
  std::uint32_t magic = 0, format = 0;
  std::uint64_t entry_size = 0, n = 0;
  if (!get(magic) || magic != kMagic || !get(format) || format != kFormat || !get(entry_size) ||
      entry_size != sizeof(Entry)) {
    return bad("not a clip store of this format");
  }
  constexpr std::uint64_t kMaxBytes = std::uint64_t{1} << 36;  // a damaged size, not a store
  ClipStore s;
  if (!get(n) || n > kMaxBytes) return bad("truncated tables");
  std::string tables(n, '\0');
  if (!in.read(tables.data(), static_cast<std::streamsize>(n))) return bad("truncated tables");
  MOTIONDB_RETURN_IF_ERROR(s.ReadTables(tables));
  if (!get(n) || n > kMaxBytes) return bad("truncated names");
  if (room > labels) {
    s.entries_.reserve(room);
    s.names_.reserve(n / std::max<std::size_t>(labels, 1) * room);
  }
  s.names_.resize(n);
  if (!in.read(s.names_.data(), static_cast<std::streamsize>(n))) return bad("truncated names");
  if (!get(n) || n > kMaxBytes / sizeof(Entry)) return bad("truncated entries");
  s.entries_.resize(n);
  if (!in.read(reinterpret_cast<char*>(s.entries_.data()),
               static_cast<std::streamsize>(n * sizeof(Entry))) ||
      in.peek() != std::char_traits<char>::eof()) {
    return bad("truncated or too long");
  }
  for (const Entry& e : s.entries_) {
    if (e.rig == kNone) continue;
    if (e.rig >= s.rigs_.size() || e.tags >= s.tags_.size() || e.major >= s.majors_.size() ||
        (e.provenance != kNone && e.provenance >= s.provenances_.size()) ||
        std::uint64_t{e.name_offset} + e.name_size > s.names_.size()) {
      return bad("an entry points outside its tables");
    }
    const Rig& r = s.rigs_[e.rig];
    for (int j : s.majors_[e.major].joints) {
      if (j < 0 || static_cast<std::size_t>(j) >= r.joint_names.size()) {
        return bad("a major joint is outside its rig");
      }
    }
    ++s.live_;
  }
  s.Reindex();
  return s;
}

void ClipStore::Reindex() {
  rig_ids_.clear();
  tag_ids_.clear();
  major_ids_.clear();
  for (std::uint32_t i = 0; i < rigs_.size(); ++i) {
    const Rig& r = rigs_[i];
    std::string key;
    PutStr(key, r.skeleton_id);
    raw::Put(key, r.joints);
    raw::Put(key, r.channels);
    PutStrs(key, r.joint_names);
    PutStrs(key, r.canonical);
    PutStr(key, r.rig);
    rig_ids_.emplace(std::move(key), i);
  }
  for (std::uint32_t i = 0; i < tags_.size(); ++i) {
    std::string key;
    PutTags(key, tags_[i]);
    tag_ids_.emplace(std::move(key), i);
  }
  for (std::uint32_t i = 0; i < majors_.size(); ++i) {
    std::string key(1, majors_[i].has_major ? '1' : '0');
    PutInts(key, majors_[i].joints);
    major_ids_.emplace(std::move(key), i);
  }
}

}  // namespace motiondb::search
