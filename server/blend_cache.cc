#include "server/blend_cache.h"

#include <algorithm>

namespace motiondb::server {

Result<std::shared_ptr<const CachedClip>> BlendCache::Get(Repository& repo, const std::string& id) {
  std::shared_ptr<const CachedClip> hit;
  {
    std::lock_guard lock(mu_);
    auto it = std::find_if(lru_.begin(), lru_.end(), [&](const Entry& e) { return e.id == id; });
    if (it != lru_.end()) {
      lru_.splice(lru_.begin(), lru_, it);
      hit = it->clip;
    }
  }
  if (hit) {
    // Still stored? (a delete does not reach this cache). Reads no bytes of the source.
    auto exists = repo.ReadClipSource(id, 0, 0);
    if (!exists.ok()) return exists.status();
    return hit;
  }
  auto data = repo.GetClipData(id);
  if (!data.ok()) return data.status();
  auto loaded = std::make_shared<CachedClip>();
  loaded->clip = std::move(data).value();
  loaded->peak = PeakAngularAcceleration(loaded->clip, 0, loaded->clip.motion.frames - 1);
  const std::size_t size = loaded->bytes();
  if (size <= max_bytes_) {
    std::lock_guard lock(mu_);
    if (std::none_of(lru_.begin(), lru_.end(), [&](const Entry& e) { return e.id == id; })) {
      lru_.push_front(Entry{id, loaded});
      bytes_ += size;
      while (bytes_ > max_bytes_) {
        bytes_ -= lru_.back().clip->bytes();
        lru_.pop_back();
      }
    }
  }
  return std::shared_ptr<const CachedClip>(std::move(loaded));
}

std::unique_ptr<BlendResult> BlendCache::TakeBuffer() {
  std::lock_guard lock(mu_);
  if (buffers_.empty()) return std::make_unique<BlendResult>();
  auto b = std::move(buffers_.back());
  buffers_.pop_back();
  return b;
}

void BlendCache::Return(std::unique_ptr<BlendResult> buffer) {
  if (!buffer) return;
  // A buffer from a blend larger than half the clip budget is not worth its idle memory.
  if (buffer->clip.motion.values.capacity() * sizeof(double) > max_bytes_ / 2) return;
  std::lock_guard lock(mu_);
  if (buffers_.size() < kMaxBuffers) buffers_.push_back(std::move(buffer));
}

std::size_t BlendCache::cached_bytes() const {
  std::lock_guard lock(mu_);
  return bytes_;
}

}  // namespace motiondb::server
