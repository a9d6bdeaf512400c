#include "search/ann_index.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <thread>

#include "engine/large_buffer.h"
#include "engine/raw_bytes.h"
#include "search/clip_store.h"
#include "search/feature_file.h"
#include "search/hnsw_file.h"
#include "search/hnswlib_include.h"
#include "search/paper_index.h"
#include "storage/clip_validation.h"
#include "storage/paper_query.h"

namespace motiondb::search {

namespace {

using Key = std::array<std::uint8_t, 32>;  // a clip id (64 hex digits) as bytes

struct KeyHash {
  std::size_t operator()(const Key& k) const {
    std::size_t h;
    std::memcpy(&h, k.data(), sizeof h);  // SHA-256 bytes: already uniform
    return h;
  }
};

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool ToKey(std::string_view id, Key& key) {
  if (id.size() != 64) return false;
  for (int i = 0; i < 32; ++i) {
    const int hi = HexValue(id[2 * i]), lo = HexValue(id[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    key[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return true;
}

std::string ToId(const Key& key) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(64, '0');
  for (int i = 0; i < 32; ++i) {
    id[2 * i] = kHex[key[i] >> 4];
    id[2 * i + 1] = kHex[key[i] & 15];
  }
  return id;
}

constexpr std::uint32_t kMetaMagic = 0x4d414e4e;  // "NNAM"
constexpr std::uint32_t kMetaFormat =
    3;  // 2: with the .codes file; 3: token, store, paper, features
constexpr std::uint32_t kMetaFormatCodes = 2;      // still read: the other files are derived
constexpr std::uint32_t kSideMagic = 0x45444953;   // "SIDE": the header of .store and .paper
constexpr std::size_t kStoreBatch = 512;           // clips read per GetClipsWithSignature
constexpr std::uint32_t kCodesMagic = 0x53444f43;  // "CODS"
constexpr std::uint32_t kCodesFormat = 1;

using raw::Get;  // engine/raw_bytes.h: the file is read by the same build on this machine
using raw::Put;

Result<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("no file " + path);
  std::string data;
  in.seekg(0, std::ios::end);
  data.resize(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (!in) return Unavailable("reading " + path + " failed");
  return data;
}

// Feature files a build or a derivation left under a temporary name when the process died
// before Save renamed them (1.6 GB at a million clips): removed before writing a new one.
void RemoveStaleFeatureTemporaries(const std::string& base) {
  const std::filesystem::path b(base);
  const std::string prefix = b.filename().string() + ".features.";
  std::error_code ec;
  const std::filesystem::path dir = b.has_parent_path() ? b.parent_path() : ".";
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    if (rest.rfind("build-", 0) == 0 || rest.rfind("derive-", 0) == 0 || rest == "tmp") {
      std::filesystem::remove(e.path(), ec);
    }
  }
}

std::uint64_t NewToken() {
  std::random_device rd;
  return (std::uint64_t{rd()} << 32) ^ rd() ^
         static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
}

// The label of every clip id, by open addressing over the labels (4 bytes a slot, at most half
// full): the keys themselves stay in Graph::keys. At a million clips 8 MB instead of the ~70
// MB of an unordered_map of 32-byte keys.
class LabelTable {
 public:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  std::optional<std::uint32_t> Find(const Key& k, const std::vector<Key>& keys) const {
    if (slots_.empty()) return std::nullopt;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = KeyHash()(k) & mask;; i = (i + 1) & mask) {
      const std::uint32_t l = slots_[i];
      if (l == kEmpty) return std::nullopt;
      if (keys[l] == k) return l;
    }
  }
  // `label` is new and keys[label] == k.
  void Insert(std::uint32_t label, const std::vector<Key>& keys) {
    if (2 * (used_ + 1) > slots_.size()) Grow(keys, std::max<std::size_t>(1024, 4 * (used_ + 1)));
    Place(label, keys);
    ++used_;
  }
  void Reserve(std::size_t n, const std::vector<Key>& keys) {
    if (2 * n > slots_.size()) Grow(keys, 2 * n);
  }

 private:
  void Place(std::uint32_t label, const std::vector<Key>& keys) {
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = KeyHash()(keys[label]) & mask;
    while (slots_[i] != kEmpty) i = (i + 1) & mask;
    slots_[i] = label;
  }
  void Grow(const std::vector<Key>& keys, std::size_t at_least) {
    std::size_t cap = 1024;
    while (cap < at_least) cap *= 2;
    std::vector<std::uint32_t> old(cap, kEmpty);
    old.swap(slots_);
    for (std::uint32_t l : old) {
      if (l != kEmpty) Place(l, keys);
    }
  }
  std::vector<std::uint32_t> slots_;
  std::size_t used_ = 0;
};

// The .store and .paper files start with the index's token and label count, so a file left
// by another index or a crash between Save's renames is not taken for this one's.
struct SideHeader {
  std::uint32_t magic = kSideMagic;
  std::uint32_t reserved = 0;
  std::uint64_t token = 0;
  std::uint64_t count = 0;
};

}  // namespace

// The HNSW graph and the clip id of every label (labels are dense: 0, 1, 2, ... in insertion
// order; a deleted clip keeps its label, marked deleted, and gets it back when re-added).
struct AnnIndex::Graph {
  explicit Graph(int dims) : space(static_cast<std::size_t>(dims)) {}
  hnswlib::L2Space space;
  std::unique_ptr<hnswlib::HierarchicalNSW<float>> hnsw;
  std::vector<Key> keys;            // by label
  std::vector<std::uint8_t> codes;  // by label, code_size bytes each
  std::size_t code_size = 0;
  PaperIndex paper;      // by label
  ClipStore store;       // by label
  FeatureFile features;  // by label; not open: no file (the caller reads the repository)
  LabelTable labels;     // by key
  std::size_t live = 0;
  // hnswlib's delete marks by label, kept here too: asking hnswlib costs a hash lookup of
  // its label map per candidate.
  std::vector<bool> deleted;  // by label
  bool IsLive(std::uint32_t label) const { return label < deleted.size() && !deleted[label]; }
};

AnnIndex::AnnIndex() = default;
AnnIndex::~AnnIndex() = default;

std::string AnnIndex::BasePath(const std::string& db_path, const SignatureSettings& settings) {
  if (db_path.empty()) return {};
  // The key holds ';' and letters only; keep it readable in the file name.
  std::string key = settings.Key();
  std::replace(key.begin(), key.end(), ';', '_');
  return db_path + ".ann-" + key;
}

std::size_t AnnIndex::size() const {
  std::shared_lock lock(mu_);
  return graph_->live;
}
std::int64_t AnnIndex::seq() const { return seq_.load(); }
bool AnnIndex::dirty() const { return dirty_.load(); }

Result<std::unique_ptr<AnnIndex>> AnnIndex::Build(CandidateStore& store,
                                                  const SignatureSettings& settings,
                                                  const AnnOptions& options,
                                                  const std::function<bool()>& cancelled,
                                                  const std::string& base) {
  std::unique_ptr<AnnIndex> index(new AnnIndex());
  index->settings_ = settings;
  index->options_ = options;
  index->base_ = base;
  index->token_ = NewToken();
  // The exact rows go to a file of this build's own (Save renames it into place).
  std::unique_ptr<FeatureFile::Writer> rows;
  if (!base.empty() && options.keep_answers) {
    RemoveStaleFeatureTemporaries(base);
    char suffix[48];
    std::snprintf(suffix, sizeof suffix, ".features.build-%016llx",
                  static_cast<unsigned long long>(index->token_));
    auto w = FeatureFile::Writer::Create(base + suffix, FlatFeatureSize(), index->token_);
    if (!w.ok()) return w.status();
    rows = std::move(*w);
  }
  // One pass over the snapshot: the first fit_sample rows (ids are SHA-256, so the first by id
  // are a random sample) fit the embedding; every row is projected as it streams.
  std::vector<std::vector<double>> sample;
  std::vector<Key> keys;
  std::vector<float> vectors;
  std::vector<std::uint8_t> codes;
  bool fitted = false;
  auto project_all = [&](const std::vector<double>& f) {
    const std::size_t at = vectors.size();
    vectors.resize(at + options.dims);
    index->embedding_.ProjectInto(f, std::span<float>(vectors.data() + at, options.dims));
    const std::size_t c = codes.size(), w = index->embedding_.code_size();
    codes.resize(c + w);
    index->embedding_.Encode(f, std::span<std::uint8_t>(codes.data() + c, w));
  };
  Result<std::int64_t> seq = store.ForEachFeaturesWithSeq(settings, [&](const FeatureRow& row) {
    if (cancelled && cancelled()) return Unavailable("cancelled");
    Key key;
    if (!ToKey(row.clip_id, key)) return Internal("stored clip id is not hex: " + row.clip_id);
    if (static_cast<int>(row.features.size()) != FlatFeatureSize()) {
      return Status::Ok();  // an older layout (v1 signature): not ranked by this index
    }
    if (rows) MOTIONDB_RETURN_IF_ERROR(rows->Write(keys.size(), row.features));
    keys.push_back(key);
    if (!fitted) {
      sample.emplace_back(row.features.begin(), row.features.end());
      if (static_cast<int>(sample.size()) < options.fit_sample) return Status::Ok();
      auto e = CandidateEmbedding::Fit(sample, options.dims);
      if (!e.ok()) return e.status();
      index->embedding_ = std::move(*e);
      fitted = true;
      for (const auto& f : sample) project_all(f);
      return Status::Ok();
    }
    project_all(std::vector<double>(row.features.begin(), row.features.end()));
    return Status::Ok();
  });
  if (!seq.ok()) return seq.status();
  if (!fitted) {
    if (sample.size() < 2) return FailedPrecondition("too few clips for a candidate index");
    auto e = CandidateEmbedding::Fit(sample, options.dims);
    if (!e.ok()) return e.status();
    index->embedding_ = std::move(*e);
    for (const auto& f : sample) project_all(f);
  }
  sample.clear();

  const std::size_t n = keys.size();
  auto graph = std::make_unique<Graph>(options.dims);
  try {
    // Little room to grow (Upsert resizes when full): at a million clips each spare slot of
    // hnswlib's level 0 costs ~340 bytes whether used or not.
    graph->hnsw = std::make_unique<hnswlib::HierarchicalNSW<float>>(
        &graph->space, std::max<std::size_t>(n + n / 32, 1024), options.m, options.ef_construction);
  } catch (const std::exception& e) {
    return ResourceExhausted(std::string("candidate index: ") + e.what());
  }
  graph->hnsw->setEf(options.ef_search);
  // Parallel insertion: hnswlib locks per node, so several threads may add at once.
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n || failed.load()) return;
      if ((i & 1023) == 0 && cancelled && cancelled()) {
        failed = true;
        return;
      }
      graph->hnsw->addPoint(vectors.data() + i * options.dims, i);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::max(1, options.build_threads); ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failed) return Unavailable("cancelled");
  // The graph holds its own copy of the embeddings: free these (160 MB at a million clips)
  // before the label map and the paper rows are built, to keep the peak lower.
  std::vector<float>().swap(vectors);
  graph->keys = std::move(keys);
  graph->labels.Reserve(n, graph->keys);
  for (std::size_t i = 0; i < n; ++i)
    graph->labels.Insert(static_cast<std::uint32_t>(i), graph->keys);
  graph->codes = std::move(codes);
  graph->code_size = index->embedding_.code_size();
  graph->deleted.assign(n, false);
  graph->live = n;
  index->graph_ = std::move(graph);
  index->seq_ = *seq;
  index->dirty_ = true;
  // A later snapshot than the features': a clip changed in between is in the feature_changes
  // log after seq, so CatchUp re-reads both its features and its row.
  if (rows) {
    auto file = rows->Finish(n);
    if (!file.ok()) return file.status();
    index->graph_->features = std::move(*file);
  }
  index->features_filled_ = true;
  MOTIONDB_RETURN_IF_ERROR(index->FillPaperIndex(store));
  if (options.keep_answers) MOTIONDB_RETURN_IF_ERROR(index->FillStore(store));
  index->store_filled_ = true;
  return index;
}

std::optional<std::uint32_t> AnnIndex::LiveLabel(const std::string& id) const {
  Key key;
  if (!ToKey(id, key)) return std::nullopt;
  const Graph& g = *graph_;
  const std::optional<std::uint32_t> label = g.labels.Find(key, g.keys);
  if (!label || !g.IsLive(*label)) return std::nullopt;
  return label;
}

Status AnnIndex::FillStore(CandidateStore& store) {
  Graph& g = *graph_;
  std::vector<std::string> ids;
  std::vector<std::uint32_t> labels;
  bool reserved = false;
  auto flush = [&]() -> Status {
    if (ids.empty()) return Status::Ok();
    auto clips = store.GetClipsWithSignature(ids, settings_);
    if (!clips.ok()) return clips.status();
    std::size_t name_bytes = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (!(*clips)[i]) continue;  // deleted meanwhile
      g.store.Put(labels[i], *(*clips)[i]);
      name_bytes += (*clips)[i]->info.name.size();
    }
    if (!reserved) {
      // From the first batch: the names of all, with 10 % to spare.
      g.store.Reserve(g.keys.size(),
                      name_bytes * g.live / std::max<std::size_t>(ids.size(), 1) * 11 / 10);
      reserved = true;
    }
    ids.clear();
    labels.clear();
    return Status::Ok();
  };
  for (std::uint32_t label = 0; label < g.keys.size(); ++label) {
    if (!g.IsLive(label)) continue;
    ids.push_back(ToId(g.keys[label]));
    labels.push_back(label);
    if (ids.size() == kStoreBatch) MOTIONDB_RETURN_IF_ERROR(flush());
  }
  MOTIONDB_RETURN_IF_ERROR(flush());
  store_filled_ = true;
  return Status::Ok();
}

Status AnnIndex::FillFeatures(CandidateStore& store) {
  Graph& g = *graph_;
  features_filled_ = true;
  if (base_.empty()) return Status::Ok();  // no file: the caller reads the repository
  RemoveStaleFeatureTemporaries(base_);
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, ".features.derive-%016llx",
                static_cast<unsigned long long>(token_));
  auto w = FeatureFile::Writer::Create(base_ + suffix, FlatFeatureSize(), token_);
  if (!w.ok()) return w.status();
  Result<std::int64_t> s =
      store.ForEachFeaturesWithSeq(settings_, [&](const FeatureRow& row) -> Status {
        Key key;
        if (!ToKey(row.clip_id, key)) return Status::Ok();
        const std::optional<std::uint32_t> label = g.labels.Find(key, g.keys);
        if (!label || static_cast<int>(row.features.size()) != FlatFeatureSize())
          return Status::Ok();
        return (*w)->Write(*label, row.features);
      });
  if (!s.ok()) return s.status();
  auto file = (*w)->Finish(g.keys.size());
  if (!file.ok()) return file.status();
  g.features = std::move(*file);
  return Status::Ok();
}

Status AnnIndex::FillPaperIndex(CandidateStore& store) {
  Graph& g = *graph_;
  Status s = store.ForEachMajor(settings_, [&](const MajorRow& row) -> Status {
    const std::optional<std::uint32_t> label = LiveLabel(row.clip_id);
    if (!label) return Status::Ok();  // not indexed (yet), or deleted
    g.paper.Put(*label, row);
    return Status::Ok();
  });
  if (s.code() == StatusCode::kFailedPrecondition) {
    // A backend without the clip_major reads: the caller asks FindPaperSimilarTop instead.
    g.paper = PaperIndex();
    paper_supported_ = false;
    s = Status::Ok();
  }
  if (s.ok()) paper_filled_ = true;
  return s;
}

namespace {

Status WriteSideFile(const std::string& path, std::uint64_t token, std::uint64_t count,
                     const std::function<Status(std::ostream&)>& body) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  SideHeader h;
  h.token = token;
  h.count = count;
  out.write(reinterpret_cast<const char*>(&h), sizeof h);
  MOTIONDB_RETURN_IF_ERROR(body(out));
  out.close();
  if (!out) return Unavailable("writing " + path + " failed");
  return Status::Ok();
}

// The stream positioned after a matching header, or an error (the part is derived again).
Result<std::unique_ptr<std::ifstream>> OpenSideFile(const std::string& path, std::uint64_t token,
                                                    std::uint64_t count) {
  auto in = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*in) return NotFound("no file " + path);
  SideHeader h;
  in->read(reinterpret_cast<char*>(&h), sizeof h);
  if (!*in || h.magic != kSideMagic || h.token != token || h.count != count) {
    return InvalidArgument(path + ": not of this index");
  }
  return in;
}

}  // namespace

Status AnnIndex::Save(const std::string& base) {
  // No CatchUp meanwhile: the graph does not change, so searches go on under the shared lock
  // while the files are written (seconds at a million clips); the exclusive lock is taken only
  // to switch the feature file over. The seq written is the state written.
  std::lock_guard serial(catch_up_mu_);
  std::shared_lock lock(mu_);
  const std::uint64_t count = graph_->keys.size();
  std::string meta;
  Put(meta, kMetaMagic);
  Put(meta, kMetaFormat);
  const std::string key = settings_.Key();
  Put(meta, static_cast<std::uint32_t>(key.size()));
  meta += key;
  const std::int64_t saved_seq = seq_.load();
  Put(meta, saved_seq);
  Put(meta, token_);
  const std::string emb = embedding_.Serialize();
  Put(meta, static_cast<std::uint64_t>(emb.size()));
  meta += emb;
  Put(meta, count);  // the ids follow, written straight from graph_->keys (32 MB at 1M)
  const std::string hnsw_tmp = base + ".hnsw.tmp", meta_tmp = base + ".meta.tmp",
                    codes_tmp = base + ".codes.tmp", store_tmp = base + ".store.tmp",
                    paper_tmp = base + ".paper.tmp";
  try {
    graph_->hnsw->saveIndex(hnsw_tmp);
  } catch (const std::exception& e) {
    return Unavailable("writing " + hnsw_tmp + ": " + e.what());
  }
  {
    std::string header;
    Put(header, kCodesMagic);
    Put(header, kCodesFormat);
    Put(header, count);
    Put(header, static_cast<std::uint32_t>(graph_->code_size));
    std::ofstream out(codes_tmp, std::ios::binary | std::ios::trunc);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(graph_->codes.data()),
              static_cast<std::streamsize>(graph_->codes.size()));
    out.close();
    if (!out) return Unavailable("writing " + codes_tmp + " failed");
  }
  // A part not filled (yet) is not written: Load then derives it again.
  const bool store = store_filled_ && options_.keep_answers,
             paper = paper_filled_ && paper_supported_;
  if (store) {
    MOTIONDB_RETURN_IF_ERROR(WriteSideFile(
        store_tmp, token_, count, [&](std::ostream& out) { return graph_->store.Write(out); }));
  }
  if (paper) {
    MOTIONDB_RETURN_IF_ERROR(WriteSideFile(paper_tmp, token_, count, [&](std::ostream& out) {
      graph_->paper.Write(out);
      return Status::Ok();
    }));
  }
  {
    std::ofstream out(meta_tmp, std::ios::binary | std::ios::trunc);
    out.write(meta.data(), static_cast<std::streamsize>(meta.size()));
    static_assert(sizeof(Key) == 32);
    out.write(reinterpret_cast<const char*>(graph_->keys.data()),
              static_cast<std::streamsize>(graph_->keys.size() * sizeof(Key)));
    out.close();
    if (!out) return Unavailable("writing " + meta_tmp + " failed");
  }
  std::error_code ec;
  // The meta last: a crash between the renames leaves the old meta with newer files, which
  // Load refuses when the label counts (or the token) differ (the graph and codes: the caller
  // rebuilds; the other parts: derived again); with equal counts the old meta's seq only makes
  // CatchUp replay changes again, which is idempotent.
  std::filesystem::rename(hnsw_tmp, base + ".hnsw", ec);
  if (!ec) std::filesystem::rename(codes_tmp, base + ".codes", ec);
  if (!ec && store) std::filesystem::rename(store_tmp, base + ".store", ec);
  if (!ec && paper) std::filesystem::rename(paper_tmp, base + ".paper", ec);
  if (ec) return Unavailable("renaming the candidate index into " + base + ": " + ec.message());
  if (graph_->features.is_open()) {
    const std::string path = base + ".features";
    const bool copy = graph_->features.SaveNeedsCopy(count, token_);
    if (copy) MOTIONDB_RETURN_IF_ERROR(graph_->features.WriteCopy(path, count, token_));
    lock.unlock();
    {
      std::unique_lock exclusive(mu_);
      MOTIONDB_RETURN_IF_ERROR(graph_->features.CommitCopy(path, count, token_, copy));
    }
    lock.lock();
  }
  // A part not written must not outlive this save: an older file of the same token and count
  // would be taken for this state.
  if (!store) std::filesystem::remove(base + ".store", ec);
  if (!paper) std::filesystem::remove(base + ".paper", ec);
  if (!graph_->features.is_open()) std::filesystem::remove(base + ".features", ec);
  ec.clear();
  std::filesystem::rename(meta_tmp, base + ".meta", ec);
  if (ec) return Unavailable("renaming the candidate index into " + base + ": " + ec.message());
  dirty_ = false;
  saved_seq_ = saved_seq;
  return Status::Ok();
}

Result<std::unique_ptr<AnnIndex>> AnnIndex::Load(const std::string& base,
                                                 const SignatureSettings& settings,
                                                 const AnnOptions& options) {
  Result<std::string> meta_bytes = ReadWholeFile(base + ".meta");
  if (!meta_bytes.ok()) return meta_bytes.status();
  if (!std::filesystem::exists(base + ".hnsw")) return NotFound("no file " + base + ".hnsw");
  std::string_view in = *meta_bytes;
  std::uint32_t magic = 0, format = 0, key_size = 0;
  if (!Get(in, magic) || magic != kMetaMagic || !Get(in, format) ||
      (format != kMetaFormat && format != kMetaFormatCodes) || !Get(in, key_size) ||
      in.size() < key_size) {
    return InvalidArgument(base + ".meta: not a candidate index of this format");
  }
  if (in.substr(0, key_size) != settings.Key()) {
    return InvalidArgument(base + ".meta: made for other settings");
  }
  in.remove_prefix(key_size);
  std::unique_ptr<AnnIndex> index(new AnnIndex());
  index->settings_ = settings;
  index->options_ = options;
  index->base_ = base;
  std::int64_t seq = 0;
  std::uint64_t emb_size = 0, count = 0;
  // Format 2 (no token): a new token, and the other parts are derived from the database.
  index->token_ = NewToken();
  if (!Get(in, seq) || (format == kMetaFormat && !Get(in, index->token_)) || !Get(in, emb_size) ||
      in.size() < emb_size) {
    return InvalidArgument(base + ".meta: truncated");
  }
  auto emb = CandidateEmbedding::Deserialize(in.substr(0, emb_size));
  if (!emb.ok()) return InvalidArgument(base + ".meta: " + emb.status().message());
  in.remove_prefix(emb_size);
  index->embedding_ = std::move(*emb);
  if (!Get(in, count) || in.size() != count * 32) {
    return InvalidArgument(base + ".meta: truncated id table");
  }
  auto graph = std::make_unique<Graph>(index->embedding_.dims());
  // Room for the clips a restart catches up (and later uploads) without growing the per-label
  // buffers: a vector that grows doubles and holds both copies for a moment (at a million
  // clips the codes alone are 200 MB). Memory reserved and not yet used is not resident.
  const std::size_t room = count + count / 8 + 1024;
  graph->keys.reserve(room);
  graph->keys.resize(count);
  for (std::uint64_t i = 0; i < count; ++i)
    std::memcpy(graph->keys[i].data(), in.data() + i * 32, 32);
  // The meta file is read: free its bytes (32 MB at a million clips) before the graph and the
  // codes come in, so they are not part of the load's peak.
  in = {};
  std::string().swap(*meta_bytes);
  {
    auto loaded = LoadHnswGraph(base + ".hnsw", &graph->space, room);
    if (!loaded.ok()) return loaded.status();
    graph->hnsw = std::move(loaded).value();
  }
  if (graph->hnsw->cur_element_count != count) {
    return InvalidArgument(base + ".hnsw holds " + std::to_string(graph->hnsw->cur_element_count) +
                           " entries, the meta file " + std::to_string(count));
  }
  graph->hnsw->setEf(options.ef_search);
  {
    // Read straight into the vector: at a million clips the codes are ~200 MB.
    std::ifstream in_codes(base + ".codes", std::ios::binary);
    if (!in_codes) return InvalidArgument("no file " + base + ".codes");
    std::uint32_t cmagic = 0, cformat = 0, width = 0;
    std::uint64_t ccount = 0;
    in_codes.read(reinterpret_cast<char*>(&cmagic), sizeof cmagic);
    in_codes.read(reinterpret_cast<char*>(&cformat), sizeof cformat);
    in_codes.read(reinterpret_cast<char*>(&ccount), sizeof ccount);
    in_codes.read(reinterpret_cast<char*>(&width), sizeof width);
    if (!in_codes || cmagic != kCodesMagic || cformat != kCodesFormat || ccount != count ||
        width != static_cast<std::uint32_t>(index->embedding_.code_size())) {
      return InvalidArgument(base + ".codes: not the feature codes of this index");
    }
    graph->code_size = width;
    graph->codes.reserve(room * width);
    AdviseHugePages(graph->codes.data(), graph->codes.capacity());
    graph->codes.resize(count * width);
    in_codes.read(reinterpret_cast<char*>(graph->codes.data()),
                  static_cast<std::streamsize>(graph->codes.size()));
    if (!in_codes || in_codes.peek() != std::char_traits<char>::eof()) {
      return InvalidArgument(base + ".codes: truncated or too long");
    }
  }
  graph->labels.Reserve(count, graph->keys);
  for (std::uint64_t i = 0; i < count; ++i)
    graph->labels.Insert(static_cast<std::uint32_t>(i), graph->keys);
  if (!options.keep_answers) {
    index->store_filled_ = index->features_filled_ = true;  // not kept: nothing to derive
  }
  // The parts that fail to open or do not match are derived again by the first CatchUp.
  if (format == kMetaFormat) {
    if (auto in_paper = OpenSideFile(base + ".paper", index->token_, count); in_paper.ok()) {
      std::string bytes((std::istreambuf_iterator<char>(**in_paper)),
                        std::istreambuf_iterator<char>());
      auto paper = PaperIndex::Deserialize(bytes, room);
      if (paper.ok()) {
        graph->paper = std::move(*paper);
        index->paper_filled_ = true;
      }
    }
  }
  if (format == kMetaFormat && options.keep_answers) {
    if (auto in_store = OpenSideFile(base + ".store", index->token_, count); in_store.ok()) {
      auto store = ClipStore::Read(**in_store, count, room);
      if (store.ok()) {
        graph->store = std::move(*store);
        index->store_filled_ = true;
      }
    }
    auto rows = FeatureFile::Open(base + ".features", FlatFeatureSize(), count, index->token_);
    if (rows.ok()) {
      graph->features = std::move(*rows);
      index->features_filled_ = true;
    }
  }
  // hnswlib 0.6.2's loadIndex leaves num_deleted_ unset; the marks themselves are in the file.
  std::size_t deleted = 0;
  graph->deleted.assign(count, false);
  for (std::uint64_t i = 0; i < count; ++i) {
    if (!graph->hnsw->isMarkedDeleted(i)) continue;
    ++deleted;
    const auto label = graph->hnsw->getExternalLabel(static_cast<hnswlib::tableint>(i));
    if (label >= count) return InvalidArgument(base + ".hnsw: a label beyond the id table");
    graph->deleted[label] = true;
  }
  graph->hnsw->num_deleted_ = deleted;
  graph->live = count - deleted;
  index->graph_ = std::move(graph);
  index->seq_ = seq;
  index->saved_seq_ = seq;
  return index;
}

Status AnnIndex::Upsert(const std::string& id, std::span<const double> features,
                        const std::optional<MajorRow>& major,
                        const std::optional<StoredClip>& clip) {
  Key key;
  if (!ToKey(id, key)) return Internal("clip id is not hex: " + id);
  if (static_cast<int>(features.size()) != FlatFeatureSize()) {
    Remove(id);  // replaced by an older layout: no longer indexed
    return Status::Ok();
  }
  const std::vector<float> v = embedding_.Project(features);
  Graph& g = *graph_;
  const std::optional<std::uint32_t> found = g.labels.Find(key, g.keys);
  auto keep_rest = [&](std::uint32_t label) {
    if (g.features.is_open()) g.features.Set(label, features);
    if (clip) {
      g.store.Put(label, *clip);
    } else {
      g.store.Remove(label);  // not readable: the caller reads it from the repository
    }
  };
  try {
    if (found) {
      const std::uint32_t label = *found;
      const auto internal = g.hnsw->label_lookup_.at(label);
      const bool was_deleted = g.hnsw->isMarkedDeleted(internal);
      g.hnsw->addPoint(v.data(), label);  // updates the vector, clears the deleted mark
      g.deleted[label] = false;
      embedding_.Encode(
          features,
          std::span<std::uint8_t>(g.codes.data() + std::size_t{label} * g.code_size, g.code_size));
      if (major) {
        g.paper.Put(label, *major);
      } else {
        g.paper.Remove(label);
      }
      keep_rest(label);
      if (was_deleted) ++g.live;
      return Status::Ok();
    }
    if (g.hnsw->cur_element_count >= g.hnsw->max_elements_) {
      g.hnsw->resizeIndex(g.hnsw->max_elements_ + g.hnsw->max_elements_ / 2 + 1024);
    }
    const auto label = static_cast<std::uint32_t>(g.keys.size());
    g.hnsw->addPoint(v.data(), label);
    g.codes.resize(g.codes.size() + g.code_size);
    embedding_.Encode(
        features,
        std::span<std::uint8_t>(g.codes.data() + std::size_t{label} * g.code_size, g.code_size));
    g.keys.push_back(key);
    g.deleted.push_back(false);
    g.labels.Insert(label, g.keys);
    if (major) g.paper.Put(label, *major);
    keep_rest(label);
    ++g.live;
  } catch (const std::exception& e) {
    return ResourceExhausted(std::string("candidate index insert: ") + e.what());
  }
  return Status::Ok();
}

void AnnIndex::Remove(const std::string& id) {
  Key key;
  if (!ToKey(id, key)) return;
  Graph& g = *graph_;
  const std::optional<std::uint32_t> label = g.labels.Find(key, g.keys);
  if (!label || !g.IsLive(*label)) return;
  g.hnsw->markDelete(*label);
  g.deleted[*label] = true;
  g.paper.Remove(*label);
  g.store.Remove(*label);
  --g.live;
}

Result<std::size_t> AnnIndex::CatchUp(CandidateStore& store) {
  std::lock_guard serial(catch_up_mu_);
  {
    // After Load: the parts the files did not hold (an older format, a damaged or missing
    // file) are read once. The index is not handed out yet, so holding the lock is free.
    std::unique_lock lock(mu_);
    const bool derive = !paper_filled_ || !store_filled_ || !features_filled_;
    if (!paper_filled_) MOTIONDB_RETURN_IF_ERROR(FillPaperIndex(store));
    if (!store_filled_) MOTIONDB_RETURN_IF_ERROR(FillStore(store));
    if (!features_filled_) MOTIONDB_RETURN_IF_ERROR(FillFeatures(store));
    if (derive) dirty_ = true;  // saved with the parts next time
  }
  Result<CandidateStore::FeatureChanges> changes =
      store.FeatureChangesSince(settings_, seq_.load());
  if (!changes.ok()) return changes.status();
  if (changes->pruned) {
    behind_log_ = true;
    return FailedPrecondition("the change log was pruned past change " +
                              std::to_string(seq_.load()) + ": the candidate index is rebuilt");
  }
  if (changes->clip_ids.empty()) {
    seq_ = changes->last_seq;
    return std::size_t{0};
  }
  // Read the current rows outside the graph lock; a change committed after this read has a
  // larger seq than last_seq and is applied by the next CatchUp.
  auto rows = store.GetFeatures(settings_, changes->clip_ids);
  if (!rows.ok()) return rows.status();
  Result<std::vector<std::optional<MajorRow>>> majors =
      std::vector<std::optional<MajorRow>>(changes->clip_ids.size());
  if (paper_supported_) majors = store.GetMajors(settings_, changes->clip_ids);
  if (!majors.ok()) return majors.status();
  Result<std::vector<std::optional<StoredClip>>> clips =
      std::vector<std::optional<StoredClip>>(changes->clip_ids.size());
  if (options_.keep_answers) clips = store.GetClipsWithSignature(changes->clip_ids, settings_);
  if (!clips.ok()) return clips.status();
  {
    std::unique_lock lock(mu_);
    for (std::size_t i = 0; i < changes->clip_ids.size(); ++i) {
      const std::string& id = changes->clip_ids[i];
      if ((*rows)[i]) {
        MOTIONDB_RETURN_IF_ERROR(Upsert(id, *(*rows)[i], (*majors)[i], (*clips)[i]));
      } else {
        Remove(id);
      }
    }
  }
  seq_ = changes->last_seq;
  dirty_ = true;
  return changes->clip_ids.size();
}

Result<std::vector<std::string>> AnnIndex::PaperTop(const Signature& query, MajorMatch match,
                                                    int limit) const {
  Result<std::vector<Label>> labels = PaperTopLabels(query, match, limit);
  if (!labels.ok()) return labels.status();
  std::vector<std::string> out;
  out.reserve(labels->size());
  std::shared_lock lock(mu_);
  for (Label label : *labels) out.push_back(ToId(graph_->keys[label]));
  return out;
}

std::vector<AnnIndex::Hit> AnnIndex::Search(std::span<const double> features, std::size_t k) const {
  std::vector<Hit> out;
  if (k == 0) return out;
  const std::vector<float> q = embedding_.Project(features);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  if (g.live == 0) return out;
  auto heap = g.hnsw->searchKnn(q.data(), std::min(k, g.live));
  const CandidateEmbedding::ApproxQuery approx = embedding_.PrepareApprox(features);
  out.resize(heap.size());
  for (std::size_t i = heap.size(); i-- > 0;) {  // the heap pops farthest first
    const std::size_t label = heap.top().second;
    out[i].distance = heap.top().first;
    out[i].id = ToId(g.keys[label]);
    out[i].approx = approx.Distance(
        std::span<const std::uint8_t>(g.codes.data() + label * g.code_size, g.code_size));
    heap.pop();
  }
  return out;
}

std::vector<std::optional<double>> AnnIndex::ApproxDistances(
    std::span<const double> features, std::span<const std::string> ids) const {
  std::vector<std::optional<double>> out(ids.size());
  if (ids.empty()) return out;
  const CandidateEmbedding::ApproxQuery approx = embedding_.PrepareApprox(features);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::optional<std::uint32_t> label = LiveLabel(ids[i]);
    if (!label) continue;
    out[i] = approx.Distance(std::span<const std::uint8_t>(
        g.codes.data() + std::size_t{*label} * g.code_size, g.code_size));
  }
  return out;
}

std::optional<Signature> AnnIndex::QuerySignature(const std::string& id) const {
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  const std::optional<std::uint32_t> label = LiveLabel(id);
  if (!label || !g.store.Has(*label)) return std::nullopt;
  std::vector<double> features(FlatFeatureSize());
  if (!g.features.Read(*label, features)) return std::nullopt;
  Signature s = g.store.QuerySignature(*label);
  s.features = std::move(features);
  return s;
}

std::vector<std::optional<double>> AnnIndex::ExactDistances(
    std::span<const double> features, std::span<const std::string> ids) const {
  std::vector<std::optional<double>> out(ids.size());
  std::vector<double> row(FlatFeatureSize());
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  if (!g.features.is_open()) return out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::optional<std::uint32_t> label = LiveLabel(ids[i]);
    if (!label || !g.features.Read(*label, row)) continue;
    out[i] = FusedDistance(features, row, embedding_.scales());
  }
  return out;
}

std::vector<std::optional<AnnIndex::Described>> AnnIndex::Describe(const Signature& query,
                                                                   std::span<const std::string> ids,
                                                                   SimilarityRule rule) const {
  std::vector<std::optional<Described>> out(ids.size());
  const CompareSide q = SideOf(query);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::optional<std::uint32_t> label = LiveLabel(ids[i]);
    if (!label || !g.store.Has(*label)) continue;
    Described d{g.store.Info(*label), CompareSides(q, g.store.Side(*label), rule)};
    d.info.id = ids[i];
    out[i] = std::move(d);
  }
  return out;
}

std::vector<AnnIndex::LabelHit> AnnIndex::SearchLabels(std::span<const double> features,
                                                       std::size_t k) const {
  std::vector<LabelHit> out;
  if (k == 0) return out;
  const std::vector<float> q = embedding_.Project(features);
  const CandidateEmbedding::ApproxQuery approx = embedding_.PrepareApprox(features);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  if (g.live == 0) return out;
  auto heap = g.hnsw->searchKnn(q.data(), std::min(k, g.live));
  out.resize(heap.size());
  for (std::size_t i = heap.size(); i-- > 0;) {  // the heap pops farthest first
    const std::size_t label = heap.top().second;
    out[i].label = static_cast<Label>(label);
    out[i].approx = approx.Distance(
        std::span<const std::uint8_t>(g.codes.data() + label * g.code_size, g.code_size));
    heap.pop();
  }
  return out;
}

Result<std::vector<AnnIndex::Label>> AnnIndex::PaperTopLabels(const Signature& query,
                                                              MajorMatch match, int limit) const {
  if (!paper_supported_) {
    return FailedPrecondition("this repository backend gives no paper-criterion rows");
  }
  // The same checks and key as the repositories' FindPaperSimilarTop.
  Result<PaperQuery> q = PlanPaperQuery(query, match, limit);
  if (!q.ok()) return q.status();
  std::vector<Label> out;
  if (q->key.empty()) return out;  // nothing can match, or nothing wanted
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  std::vector<PaperIndex::Match> found = g.paper.Top(match, q->key, q->ec, q->sigma, limit);
  // Ties by id: the key bytes sort as the hex ids do.
  std::sort(found.begin(), found.end(), [&](const auto& a, const auto& b) {
    return a.delta_energy != b.delta_energy ? a.delta_energy < b.delta_energy
                                            : g.keys[a.label] < g.keys[b.label];
  });
  if (found.size() > static_cast<std::size_t>(limit)) found.resize(limit);
  out.reserve(found.size());
  for (const PaperIndex::Match& m : found) out.push_back(static_cast<Label>(m.label));
  return out;
}

std::optional<AnnIndex::Label> AnnIndex::LabelOf(const std::string& id) const {
  std::shared_lock lock(mu_);
  return LiveLabel(id);
}

std::string AnnIndex::IdOf(Label label) const {
  std::shared_lock lock(mu_);
  return label < graph_->keys.size() ? ToId(graph_->keys[label]) : std::string();
}

std::vector<AnnIndex::ClipKey> AnnIndex::KeysOf(std::span<const Label> labels) const {
  std::vector<ClipKey> out(labels.size());
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] < g.keys.size()) out[i] = g.keys[labels[i]];
  }
  return out;
}

bool AnnIndex::ParseKey(std::string_view id, ClipKey& key) { return ToKey(id, key); }

std::vector<std::optional<double>> AnnIndex::ApproxByLabel(std::span<const double> features,
                                                           std::span<const Label> labels) const {
  std::vector<std::optional<double>> out(labels.size());
  if (labels.empty()) return out;
  const CandidateEmbedding::ApproxQuery approx = embedding_.PrepareApprox(features);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!g.IsLive(labels[i])) continue;
    out[i] = approx.Distance(std::span<const std::uint8_t>(
        g.codes.data() + std::size_t{labels[i]} * g.code_size, g.code_size));
  }
  return out;
}

std::vector<std::optional<double>> AnnIndex::ExactByLabel(std::span<const double> features,
                                                          std::span<const Label> labels) const {
  std::vector<std::optional<double>> out(labels.size());
  const std::size_t width = static_cast<std::size_t>(FlatFeatureSize());
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  if (!g.features.is_open()) return out;
  std::vector<std::uint64_t> rows;
  std::vector<std::size_t> at;  // index into labels
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!g.IsLive(labels[i])) continue;
    rows.push_back(labels[i]);
    at.push_back(i);
  }
  std::vector<double> values(rows.size() * width);
  const std::vector<bool> found = g.features.ReadRows(rows, values);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (!found[k]) continue;
    out[at[k]] = FusedDistance(features, std::span<const double>(values.data() + k * width, width),
                               embedding_.scales());
  }
  return out;
}

std::vector<std::optional<AnnIndex::Described>> AnnIndex::DescribeByLabel(
    const Signature& query, std::span<const Label> labels, SimilarityRule rule) const {
  std::vector<std::optional<Described>> out(labels.size());
  const CompareSide q = SideOf(query);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!g.IsLive(labels[i]) || !g.store.Has(labels[i])) continue;
    Described d{g.store.Info(labels[i]), CompareSides(q, g.store.Side(labels[i]), rule)};
    d.info.id = ToId(g.keys[labels[i]]);
    out[i] = std::move(d);
  }
  return out;
}

std::vector<AnnIndex::FilterVerdict> AnnIndex::FilterByLabel(std::span<const Label> labels,
                                                             const SimilarFilter& filter) const {
  std::vector<FilterVerdict> out(labels.size(), FilterVerdict::kFails);
  std::shared_lock lock(mu_);
  const Graph& g = *graph_;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!g.IsLive(labels[i])) continue;
    if (!g.store.Has(labels[i])) {
      out[i] = FilterVerdict::kUnknown;
    } else if (g.store.Matches(labels[i], filter)) {
      out[i] = FilterVerdict::kPasses;
    }
  }
  return out;
}

std::size_t AnnIndex::stored_clips() const {
  std::shared_lock lock(mu_);
  return graph_->store.size();
}

bool AnnIndex::has_feature_rows() const {
  std::shared_lock lock(mu_);
  return graph_->features.is_open();
}

}  // namespace motiondb::search
