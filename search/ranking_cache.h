// The stored library as FindSimilar ranks it: every signature with one settings key, in clip id
// order, and a RankingIndex built over their features. Building the index costs O(n^2)
// distances, so the cache keeps the last one per settings key and rebuilds it only when the
// library changed.
//
// Invalidation is by generation: the service calls Invalidate() after every successful change
// of the stored clips (an upload that created a clip, a stored blend, a delete), and
// Repository::Generation() moves with every write another process commits to a shared
// database (PostgreSQL replicas). Get() rebuilds an entry older than either.
//
// Large libraries (at least SearchOptions::min_clips signatures with one settings key) are not
// ranked this way: Plan() hands out an AnnIndex (ann_index.h) instead, loaded from its files
// (beside the database, or in SearchOptions::index_dir) or built once, in the background (Warm
// starts it at startup, so the daemon serves health checks while it loads), and caught up from
// the database's feature_changes log after every change. While it loads, Plan() says kScan:
// the query is answered by one exact pass over the feature rows (similar_search.h). Small
// libraries keep the exact path, so the retrieval figures (eval-retrieval, engine tests) are
// those of RankingIndex.
//
// Replicas (several processes on one shared database, PostgreSQL): a change this process made
// is caught up by the next query (Invalidate); other processes' changes by a background thread
// that reads Repository::Generation() every SearchOptions::poll_ms and catches the indexes up,
// so a query on the index path reads nothing from the database and another replica's write
// is in the answers within poll_ms (plus the catch-up's own time). The same thread saves a
// changed index every save_seconds, records this process's position in the change log (the
// seq its saved files resume from; CandidateStore::RecordReplicaPosition) and prunes the log
// below every live replica's position (PruneFeatureChanges). An index whose position was
// pruned past (this process was taken for dead) is rebuilt, answering by kScan meanwhile.
//
// Thread-safe: one mutex guards the entries; a rebuild happens under it (concurrent queries
// wait instead of building the same index twice). Get() hands out a shared_ptr to an immutable
// library, so ranking runs outside the lock and an entry replaced meanwhile stays alive for
// the queries still using it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/status.h"
#include "search/ann_index.h"
#include "storage/candidate_store.h"
#include "storage/repository.h"

namespace motiondb::search {

// One snapshot of the library for one settings key. ids[i] is the clip of signatures[i];
// index was built from signatures[i].features in the same order. tag_set[i] indexes tag_sets
// (the clip's tags) and derived[i] says whether it is a stored blend, for the filters
// (similar_search.h); a clip the listing did not see (deleted during the build) has
// tag_set[i] == kNoTags and matches no filter.
struct RankedLibrary {
  static constexpr std::uint32_t kNoTags = 0xffffffffu;
  std::vector<std::string> ids;
  std::vector<Signature> signatures;
  RankingIndex index;
  std::vector<std::uint32_t> tag_set;
  std::vector<Tags> tag_sets;
  std::vector<bool> derived;
};

// What happened to a candidate index in the background, for the daemon's log.
struct IndexEvent {
  // "loaded" (from its files), "built" (from the signatures), "behind_log" (its position was
  // pruned past: rebuilding), "failed" (detail says why).
  std::string what;
  std::string settings;  // SignatureSettings::Key()
  std::size_t clips = 0;
  double seconds = 0;  // since the load or build started
  std::string detail;
};

// How FindSimilar chooses and runs its path (the daemon's config: ann_min_clips,
// ann_clip_store, index_*; server/config.h).
struct SearchOptions {
  // Libraries with at least this many signatures (for the queried settings) use the candidate
  // index.
  std::int64_t min_clips = 20000;
  AnnOptions ann;
  // Write the index next to the database after building it and, if it changed, on destruction.
  bool persist = true;
  // How long a query waits for an index that is still being built before it is answered by
  // the scan path instead.
  int wait_ms = 1000;
  // The same for an index read from its files (a restart): that takes seconds (3.6 s at a
  // million clips), and the scan it would answer by instead takes longer (~11 s there).
  int load_wait_ms = 10000;
  // The folder the candidate index files live in (IndexDir: one process's own), named
  // library-<CandidateStore::LibraryId>.ann-<settings>.*; "" = beside the database file, or in
  // memory only (rebuilt at every start) for a repository without a file.
  std::string index_dir;
  // The name this process records its change-log position under; "" = one made for this
  // process (hostname, pid, random), which goes stale when it exits.
  std::string replica;
  // How often, in ms, the background thread checks for other processes' writes and catches the
  // indexes up; 0 = every query on the index path reads Repository::Generation() and catches up
  // itself (the thread then only saves and refreshes the position, every second).
  int poll_ms = 1000;
  // A changed index is saved this often, in seconds, which moves this process's position in
  // the change log forward; 0 = only after a build and on destruction.
  int save_seconds = 600;
  // Pruning ignores a replica whose position was not refreshed for this long (seconds); it
  // rebuilds its index when it comes back.
  int stale_seconds = 3600;
  // Called (from a background thread) when an index is ready, found behind the log, or failed.
  std::function<void(const IndexEvent&)> on_event;
};

// Which way a query is answered (similar_search.h).
enum class SearchPath {
  kExact,  // small library: RankingIndex over all of it (Get)
  kIndex,  // large library: the candidate index
  kScan,   // large library whose index is not ready: one pass over the feature rows
};

struct SearchPlan {
  SearchPath path = SearchPath::kExact;
  std::shared_ptr<AnnIndex> index;  // set for kIndex
};

class RankingCache {
 public:
  explicit RankingCache(SearchOptions options = {});
  // Stops background loading and saves every changed candidate index (see SearchOptions::persist).
  ~RankingCache();
  RankingCache(const RankingCache&) = delete;
  RankingCache& operator=(const RankingCache&) = delete;
  // At most this many settings keys are kept; a further key evicts the oldest built.
  static constexpr std::size_t kMaxEntries = 4;

  // Marks every entry stale. Call after the change is committed to the repository.
  void Invalidate() { generation_.fetch_add(1, std::memory_order_acq_rel); }

  // The library for `settings`, rebuilt from repo.ForEachSignature when stale or absent.
  // `cancelled` is polled during the scan; a cancelled or failed scan caches nothing and
  // returns its status.
  Result<std::shared_ptr<const RankedLibrary>> Get(Repository& repo,
                                                   const SignatureSettings& settings,
                                                   const std::function<bool()>& cancelled);

  // How many indexes were built so far (for tests and diagnostics).
  std::uint64_t builds() const;

  // Decides, for `settings`, between the exact path and the candidate index, and starts
  // loading (or building) the index in the background when the library is large. Returns at
  // once. `repo` must outlive the cache.
  void Warm(Repository& repo, const SignatureSettings& settings = {});

  // The path for `settings`: kExact when the library is small (rank with Get), kIndex with
  // the candidate index caught up with the repository's changes, or kScan while the index is
  // still loading after waiting up to SearchOptions::wait_ms, or load_wait_ms while it is read
  // from its files (polling `cancelled`). An index
  // whose build failed gives that error.
  Result<SearchPlan> Plan(Repository& repo, const SignatureSettings& settings,
                          const std::function<bool()>& cancelled);

  // For tests and diagnostics: how many candidate indexes were built from the signatures, how
  // many were loaded from files, and how many loaded or running ones were found behind the
  // pruned change log (and rebuilt).
  std::uint64_t ann_builds() const { return ann_builds_.load(); }
  std::uint64_t ann_loads() const { return ann_loads_.load(); }
  std::uint64_t ann_behind_log() const { return ann_behind_log_.load(); }
  // The name this process records its change-log position under.
  const std::string& replica() const { return replica_; }
  // The base path of `settings`' index files for this repository ("" = kept in memory only).
  std::string IndexBase(CandidateStore& store, const SignatureSettings& settings) const;
  // One round of the background thread (catch up, save when due, record the position, prune);
  // public for tests that drive it without waiting for the thread.
  void PollOnce();

 private:
  struct AnnSlot {
    enum class State { kExact, kLoading, kReady, kFailed };
    State state = State::kExact;
    std::uint64_t generation = 0;  // kExact: counted at; kReady: caught up at
    // Repository::Generation() seen at the last decision (kExact) or catch-up (kReady): other
    // processes' writes to a shared database (PostgreSQL replicas) move only this one.
    std::int64_t repo_generation = -1;
    bool decided = false;
    std::shared_ptr<AnnIndex> index;
    Status error;
    std::string base;  // file base path; "" = in memory only (a repository without a file)
    SignatureSettings settings;
    bool from_files = false;  // kLoading: read from its files, not built
  };
  // Caller holds ann_mu_.
  void DecideLocked(Repository& repo, const SignatureSettings& settings, AnnSlot& slot,
                    std::uint64_t generation);
  // Starts loading (or, with `rebuild`, building) the slot's index on a worker thread.
  void StartLoadLocked(CandidateStore& store, const SignatureSettings& settings, AnnSlot& slot,
                       bool rebuild);
  void LoadInBackground(CandidateStore& store, const SignatureSettings& settings,
                        const std::string& base, bool rebuild);
  // The position to record: nullopt = none (no index), a nullopt inside = hold the log (an
  // index loading or not saved yet). Caller holds ann_mu_.
  std::optional<std::optional<std::int64_t>> PositionLocked() const;
  void RecordPosition(CandidateStore& store, bool force);
  void PollLoop();

  const SearchOptions config_;
  const std::string replica_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> ann_builds_{0};
  std::atomic<std::uint64_t> ann_loads_{0};
  std::atomic<std::uint64_t> ann_behind_log_{0};
  mutable std::mutex ann_mu_;
  std::condition_variable ann_cv_;
  std::map<std::string, AnnSlot> ann_;  // by SignatureSettings::Key(); guarded by ann_mu_
  std::vector<std::thread> workers_;    // guarded by ann_mu_; joined by the destructor
  Repository* repo_ = nullptr;          // the repository of the indexes; guarded by ann_mu_
  std::thread poller_;                  // started with the first index; joined by the destructor
  std::mutex poll_mu_;                  // one PollOnce at a time; guards the fields below
  std::chrono::steady_clock::time_point last_save_{};
  std::chrono::steady_clock::time_point last_record_{};
  std::optional<std::optional<std::int64_t>> recorded_;  // the position last recorded

  struct Entry {
    std::uint64_t generation = 0;
    // Repository::Generation() when built: other processes' writes to a shared database
    // (PostgreSQL replicas) move it; SQLite's stays 0, local changes move generation_.
    std::int64_t repo_generation = 0;
    std::uint64_t built_order = 0;
    std::shared_ptr<const RankedLibrary> library;
  };

  std::atomic<std::uint64_t> generation_{0};
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;  // by SignatureSettings::Key(); guarded by mu_
  std::uint64_t builds_ = 0;              // guarded by mu_
};

}  // namespace motiondb::search
