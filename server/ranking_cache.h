// The stored library as FindSimilar ranks it: every signature with one settings key, in clip id
// order, and a RankingIndex built over their features. Building the index costs O(n^2)
// distances, so the service keeps the last one per settings key and rebuilds it only when the
// library changed.
//
// Invalidation is by generation: the service calls Invalidate() after every successful change
// of the stored clips (an upload that created a clip, a stored blend, a delete). Get() rebuilds
// an entry whose generation is older than the current one.
//
// Thread-safe: one mutex guards the entries; a rebuild happens under it (concurrent queries
// wait instead of building the same index twice). Get() hands out a shared_ptr to an immutable
// library, so ranking runs outside the lock and an entry replaced meanwhile stays alive for
// the queries still using it. Changes made to the repository by another process are not seen
// until this service changes the library itself.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/status.h"
#include "storage/repository.h"

namespace motiondb::server {

// One snapshot of the library for one settings key. ids[i] is the clip of signatures[i];
// index was built from signatures[i].features in the same order.
struct RankedLibrary {
  std::vector<std::string> ids;
  std::vector<Signature> signatures;
  RankingIndex index;
};

class RankingCache {
 public:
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

 private:
  struct Entry {
    std::uint64_t generation = 0;
    std::uint64_t built_order = 0;
    std::shared_ptr<const RankedLibrary> library;
  };

  std::atomic<std::uint64_t> generation_{0};
  mutable std::mutex mu_;
  std::map<std::string, Entry> entries_;  // by SignatureSettings::Key(); guarded by mu_
  std::uint64_t builds_ = 0;              // guarded by mu_
};

}  // namespace motiondb::server
