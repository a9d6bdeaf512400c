#include "server/ranking_cache.h"

#include <algorithm>
#include <utility>

namespace motiondb::server {

Result<std::shared_ptr<const RankedLibrary>> RankingCache::Get(
    Repository& repo, const SignatureSettings& settings, const std::function<bool()>& cancelled) {
  const std::string key = settings.Key();
  std::lock_guard<std::mutex> lock(mu_);
  // Read before scanning: a change committed after this read bumps the generation past the
  // one recorded, so the next Get rebuilds (at worst once more than needed, never stale).
  const std::uint64_t generation = generation_.load(std::memory_order_acquire);
  auto it = entries_.find(key);
  if (it != entries_.end() && it->second.generation == generation) return it->second.library;

  auto library = std::make_shared<RankedLibrary>();
  Status scan = repo.ForEachSignature(
      settings, [&](std::string_view id, const Signature& signature) -> Status {
        if (cancelled && cancelled()) return Unavailable("cancelled");
        library->ids.emplace_back(id);
        library->signatures.push_back(signature);
        return Status::Ok();
      });
  if (!scan.ok()) return scan;
  std::vector<std::vector<double>> features;
  features.reserve(library->signatures.size());
  for (const Signature& s : library->signatures) features.push_back(s.features);
  library->index = RankingIndex::Build(features);

  if (it == entries_.end() && entries_.size() >= kMaxEntries) {
    auto oldest = std::min_element(
        entries_.begin(), entries_.end(),
        [](const auto& a, const auto& b) { return a.second.built_order < b.second.built_order; });
    entries_.erase(oldest);
  }
  ++builds_;
  Entry& entry = entries_[key];
  entry.generation = generation;
  entry.built_order = builds_;
  entry.library = std::move(library);
  return entry.library;
}

std::uint64_t RankingCache::builds() const {
  std::lock_guard<std::mutex> lock(mu_);
  return builds_;
}

}  // namespace motiondb::server
