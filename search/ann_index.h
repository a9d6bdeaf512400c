// The candidate index behind FindSimilar on a large library: every stored clip's
// CandidateEmbedding (engine/candidate_embedding.h) in an hnswlib HNSW graph, so a query reads
// a few hundred graph nodes instead of every row. Callers re-rank the candidates exactly with
// FusedDistance and the embedding's frozen scales.
//
// Beside the graph it keeps every clip's paper-criterion row (paper_index.h: major-set keys,
// EC and spread; filled from the database's clip_major rows when built or first caught up
// after a load) and every clip's feature code (CandidateEmbedding::Encode: one byte per
// feature, 208 bytes a clip), so Search scores its candidates by an approximate fused distance
// without reading their features from the database; callers re-rank the best few exactly.
//
// It also keeps what a query's answer needs, so that a large library's FindSimilar reads
// nothing from the database when the query is a stored clip: every clip's ClipInfo and the
// fields Compare reads (clip_store.h, ~72 bytes + the name a clip), and every clip's exact
// feature row in a file beside the database (feature_file.h; the exact re-rank reads 30 rows
// with one pread each). A clip missing from either (a backend without a file, a clip caught
// up from the log whose rows were not readable) is read from the repository by the caller.
//
// Persistence: Save writes <base>.meta (embedding, clip ids by label, the last feature change
// covered, the index's token), <base>.hnsw (the graph), <base>.codes (the feature codes by
// label), <base>.store (clip_store.h), <base>.paper (paper_index.h) and <base>.features
// (feature_file.h) next to the database; Load reads them back without touching the
// signatures. The last four carry the meta's token and label count: one that does not match
// (damaged, older, or left by a crash between the renames) is derived again from the database
// at the first CatchUp, as are those of an index of format 2 (which had none of them). The
// database's feature_changes log (schema v4) says what changed since: CatchUp re-reads those clips'
// features and inserts, replaces or marks deleted.
//
// Thread-safe: Search runs concurrently with other searches; CatchUp serialises with itself
// and takes an exclusive lock only while it edits the graph.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/candidate_embedding.h"
#include "engine/similarity.h"
#include "engine/status.h"
#include "search/similar_filter.h"
#include "storage/candidate_store.h"

namespace motiondb::search {

struct AnnOptions {
  int dims = 40;              // embedding size
  int m = 16;                 // HNSW links per node
  int ef_construction = 100;  // HNSW build beam
  // HNSW query beam; hnswlib searches with max(ef_search, k), so 100 means "the k asked for"
  // (101 for limit 10). 160 gave the same recall@10 at 1M (AnnScaleTest.RecallOnAPersistedLibrary:
  // the exact neighbours the candidates miss are far in the embedding, not lost by the walk).
  int ef_search = 100;
  int fit_sample = 4096;  // clips the embedding is fitted on (the first by id: random)
  int build_threads = 2;  // insertion threads for Build (hnswlib locks per node)
  // Keep the clip store and the feature rows (the answers from memory). false: every answer
  // reads its results from the repository (config ann_clip_store: false; for comparisons and
  // tests).
  bool keep_answers = true;
};

// How FindSimilar's large-library answer uses the index (search/similar_search.cc; the
// recall tests take the same counts): candidates from the graph per result returned, at least
// kAnnMinCandidates; the best limit + max(kAnnMinExactExtra, limit / 4) of them by the
// approximate distance are re-ranked exactly. At 1,000,000 clips recall@10 against the exact
// ranking is 0.990 with 200 candidates and 30 re-ranked, 0.952 with 100 and 15
// (AnnIndexTest.RecallAgainstCandidatesAndDims, docs/search.md).
inline constexpr std::size_t kAnnCandidatesPerResult = 4;
inline constexpr std::size_t kAnnMinCandidates = 200;
inline constexpr std::size_t kAnnMinExactExtra = 20;
constexpr std::size_t AnnCandidates(std::size_t limit) {
  return std::max(kAnnMinCandidates, kAnnCandidatesPerResult * limit);
}
constexpr std::size_t AnnExact(std::size_t limit) {
  return limit + std::max(kAnnMinExactExtra, limit / 4);
}

class AnnIndex {
 public:
  ~AnnIndex();
  AnnIndex(const AnnIndex&) = delete;
  AnnIndex& operator=(const AnnIndex&) = delete;

  // Builds over every signature with `settings` (one snapshot); `cancelled` is polled.
  // With a `base` path (AnnIndex::BasePath) the exact feature rows are written beside the
  // database as they stream (under a temporary name until Save); without one they are not
  // kept and the caller reads them from the repository.
  static Result<std::unique_ptr<AnnIndex>> Build(CandidateStore& store,
                                                 const SignatureSettings& settings,
                                                 const AnnOptions& options,
                                                 const std::function<bool()>& cancelled,
                                                 const std::string& base = "");
  // Reads what Save wrote. kNotFound when the files are absent, kInvalidArgument when they are
  // damaged or made for other settings or another layout (the caller rebuilds).
  static Result<std::unique_ptr<AnnIndex>> Load(const std::string& base,
                                                const SignatureSettings& settings,
                                                const AnnOptions& options);
  // Writes every file under a temporary name, then renames them into place, the meta last.
  // When rows changed since the feature file was written, it is copied anew (1.6 GB at a
  // million clips). Searches go on meanwhile (the shared lock; the exclusive one only to
  // switch the feature file); CatchUp waits for it.
  Status Save(const std::string& base);

  // Applies every feature change logged after seq(); returns how many clips it synced. The
  // first call after Load derives the parts the files lacked (paper rows, clip store, feature
  // rows) from the repository. kFailedPrecondition, with behind_log() true from then on, when
  // the log was pruned past seq() (CandidateStore::PruneFeatureChanges): the changes in
  // between are gone and the index must be rebuilt.
  Result<std::size_t> CatchUp(CandidateStore& store);
  bool behind_log() const { return behind_log_.load(); }

  struct Hit {
    std::string id;
    float distance = 0;  // squared Euclidean distance of the embeddings
    double approx =
        0;  // approximate fused distance of the query to this clip's feature code (ApproxQuery)
  };
  // Up to k live entries nearest to the features' embedding, nearest first.
  std::vector<Hit> Search(std::span<const double> features, std::size_t k) const;
  // CandidateStore::FindPaperSimilarTop answered from memory: ids of the indexed clips that pass
  // the paper criterion against `query` by `match`, at most `limit`, the smallest EC
  // difference first (ties by id). kInvalidArgument for a query without a finite major group.
  // kFailedPrecondition when the repository has no ForEachMajor / GetMajors (the caller asks
  // CandidateStore::FindPaperSimilarTop instead): see has_paper_rows().
  Result<std::vector<std::string>> PaperTop(const Signature& query, MajorMatch match,
                                            int limit) const;
  // Whether PaperTop answers from memory (false on a backend without the clip_major reads).
  bool has_paper_rows() const { return paper_supported_.load(); }
  // The approximate fused distance (ApproxQuery) to each clip's feature code; nullopt for a clip
  // the index does not hold (not stored, deleted, or an older feature layout).
  std::vector<std::optional<double>> ApproxDistances(std::span<const double> features,
                                                     std::span<const std::string> ids) const;

  // The stored query clip as FindSimilar reads it, from memory: its exact features and the
  // fields ClipStore::QuerySignature holds. nullopt when the index lacks either (the caller
  // reads the signature from the repository).
  std::optional<Signature> QuerySignature(const std::string& id) const;
  // FusedDistance (the embedding's scales) of the query to each clip's exact feature row from
  // the feature file; nullopt where the index has no row (the caller reads those).
  std::vector<std::optional<double>> ExactDistances(std::span<const double> features,
                                                    std::span<const std::string> ids) const;
  // Each clip's ClipInfo and its Compare against `query` (distance left 0), from the clip
  // store; nullopt where the store has no entry (the caller reads those).
  struct Described {
    ClipInfo info;
    Comparison comparison;
  };
  std::vector<std::optional<Described>> Describe(const Signature& query,
                                                 std::span<const std::string> ids,
                                                 SimilarityRule rule) const;
  // The same calls by label, for one query's answer (server/similarity_handler.cc): a label
  // names an indexed clip without its 64-digit hex id, which is made only for the results
  // returned. A clip keeps its label for the index's life (replaced, deleted, uploaded again).
  // A label whose clip is deleted meanwhile gives nullopt, as its id would.
  using Label = std::uint32_t;
  using ClipKey = std::array<std::uint8_t, 32>;  // an id's bytes: they sort as the hex ids do
  struct LabelHit {
    Label label = 0;
    double approx = 0;  // as Hit::approx
  };
  std::vector<LabelHit> SearchLabels(std::span<const double> features, std::size_t k) const;
  Result<std::vector<Label>> PaperTopLabels(const Signature& query, MajorMatch match,
                                            int limit) const;
  std::optional<Label> LabelOf(const std::string& id) const;  // a live clip's label
  std::string IdOf(Label label) const;
  std::vector<ClipKey> KeysOf(std::span<const Label> labels) const;
  static bool ParseKey(std::string_view id, ClipKey& key);  // false: not 64 hex digits
  std::vector<std::optional<double>> ApproxByLabel(std::span<const double> features,
                                                   std::span<const Label> labels) const;
  std::vector<std::optional<double>> ExactByLabel(std::span<const double> features,
                                                  std::span<const Label> labels) const;
  // Whether each label's clip passes `filter`, from the clip store (no repository read).
  enum class FilterVerdict : std::uint8_t {
    kFails,  // fails it, or the label's clip is deleted
    kPasses,
    kUnknown,  // the clip store has no entry (ann.keep_answers off): the caller checks
  };
  std::vector<FilterVerdict> FilterByLabel(std::span<const Label> labels,
                                           const SimilarFilter& filter) const;
  // Described::info.id is filled.
  std::vector<std::optional<Described>> DescribeByLabel(const Signature& query,
                                                        std::span<const Label> labels,
                                                        SimilarityRule rule) const;

  // Entries in the clip store and rows in the feature file (for tests and the memory figures).
  std::size_t stored_clips() const;
  bool has_feature_rows() const;

  const CandidateEmbedding& embedding() const { return embedding_; }
  std::size_t size() const;  // live entries
  std::int64_t seq() const;  // last feature change covered
  bool dirty() const;        // changed since built or loaded / saved
  // The seq of the files last written by Save or read by Load (a restart resumes the log
  // there); -1 when neither happened (built, not saved yet).
  std::int64_t saved_seq() const { return saved_seq_.load(); }

  // The base path of the files for this database and settings ("" when the repository has no
  // file).
  static std::string BasePath(const std::string& db_path, const SignatureSettings& settings);

 private:
  struct Graph;
  AnnIndex();
  // mu_ held exclusively for these three.
  Status Upsert(const std::string& id, std::span<const double> features,
                const std::optional<MajorRow>& major, const std::optional<StoredClip>& clip);
  void Remove(const std::string& id);
  Status FillPaperIndex(CandidateStore& store);  // every clip_major row of the indexed clips
  Status FillStore(CandidateStore& store);       // every indexed clip's ClipInfo and signature
  Status FillFeatures(CandidateStore& store);    // every indexed clip's feature row, into a file
  std::optional<std::uint32_t> LiveLabel(const std::string& id) const;  // mu_ held

  SignatureSettings settings_;
  AnnOptions options_;
  CandidateEmbedding embedding_;
  std::unique_ptr<Graph> graph_;
  mutable std::shared_mutex mu_;  // graph edits exclusive, searches shared
  std::mutex catch_up_mu_;        // one CatchUp at a time
  std::atomic<std::int64_t> seq_{0};
  std::atomic<std::int64_t> saved_seq_{-1};
  std::atomic<bool> behind_log_{false};
  mutable std::atomic<bool> dirty_{false};   // cleared by Save
  bool paper_filled_ = false;                // under mu_ (set by Build, or the first CatchUp)
  bool store_filled_ = false;                // likewise for the clip store
  bool features_filled_ = false;             // likewise for the feature file
  std::string base_;                         // where the feature file goes ("": none)
  std::uint64_t token_ = 0;                  // ties the files of one index together
  std::atomic<bool> paper_supported_{true};  // false: the backend lacks ForEachMajor
};

}  // namespace motiondb::search
