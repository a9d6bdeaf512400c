// What makes repeated server-side blends of long clips cheap (issue #6: a 10,000-frame,
// 60-joint blend in under 5 ms): decoded clips kept by id with their whole-clip peak angular
// acceleration (BlendQuality::source_*_peak), and reusable output buffers, so a blend neither
// decodes two large motion blobs nor first-touches a fresh output array on every call.
//
// Clips are content-addressed and never change, so a cached clip is never stale; it may have
// been deleted, which the caller checks on every hit (Repository::ReadClipSource of 0 bytes).
// Memory is bounded: at most max_bytes of decoded motion (least recently used evicted first)
// and at most kMaxBuffers idle output buffers of up to max_bytes / 2 each. Thread-safe (one mutex;
// the loads and the blend itself run outside it).
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/blend.h"
#include "storage/repository.h"

namespace motiondb::server {

struct CachedClip {
  Clip clip;
  double peak = 0;  // PeakAngularAcceleration over the whole clip
  std::size_t bytes() const { return clip.motion.values.size() * sizeof(double); }
};

class BlendCache {
 public:
  static constexpr std::size_t kDefaultMaxBytes = std::size_t{128} << 20;
  static constexpr std::size_t kMaxBuffers = 2;

  explicit BlendCache(std::size_t max_bytes = kDefaultMaxBytes) : max_bytes_(max_bytes) {}

  // The clip with this id: from the cache after checking that the repository still holds it,
  // else decoded through repo.GetClipData (and kept when it fits). Errors are the
  // repository's (kNotFound for an unknown or deleted id).
  Result<std::shared_ptr<const CachedClip>> Get(Repository& repo, const std::string& id);

  // An output buffer for BlendInto: an idle one (its arrays already sized and touched) or a
  // new one. Give it back with Return when done.
  std::unique_ptr<BlendResult> TakeBuffer();
  void Return(std::unique_ptr<BlendResult> buffer);

  std::size_t cached_bytes() const;

 private:
  struct Entry {
    std::string id;
    std::shared_ptr<const CachedClip> clip;
  };
  const std::size_t max_bytes_;
  mutable std::mutex mu_;
  std::list<Entry> lru_;                               // GUARDED_BY(mu_): most recently used first
  std::size_t bytes_ = 0;                              // GUARDED_BY(mu_)
  std::vector<std::unique_ptr<BlendResult>> buffers_;  // GUARDED_BY(mu_)
};

// One output buffer taken from a BlendCache for the length of a call, given back on
// destruction (every return path of a handler).
class BlendBufferLease {
 public:
  explicit BlendBufferLease(BlendCache& cache) : cache_(cache), buffer_(cache.TakeBuffer()) {}
  BlendBufferLease(const BlendBufferLease&) = delete;
  BlendBufferLease& operator=(const BlendBufferLease&) = delete;
  ~BlendBufferLease() { cache_.Return(std::move(buffer_)); }
  BlendResult& operator*() { return *buffer_; }
  BlendResult* operator->() { return buffer_.get(); }

 private:
  BlendCache& cache_;
  std::unique_ptr<BlendResult> buffer_;
};

}  // namespace motiondb::server
