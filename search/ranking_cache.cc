#include "search/ranking_cache.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <utility>

namespace motiondb::search {

Result<std::shared_ptr<const RankedLibrary>> RankingCache::Get(
    Repository& repo, const SignatureSettings& settings, const std::function<bool()>& cancelled) {
  const std::string key = settings.Key();
  std::lock_guard<std::mutex> lock(mu_);
  // Read before scanning: a change committed after this read bumps the generation past the
  // one recorded, so the next Get rebuilds (at worst once more than needed, never stale).
  const std::uint64_t generation = generation_.load(std::memory_order_acquire);
  auto repo_generation = repo.Generation();
  if (!repo_generation.ok()) return repo_generation.status();
  auto it = entries_.find(key);
  if (it != entries_.end() && it->second.generation == generation &&
      it->second.repo_generation == *repo_generation) {
    return it->second.library;
  }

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
  // The filters' fields (tags, derived) of every clip, from the listing: one pass of pages.
  library->tag_set.assign(library->ids.size(), RankedLibrary::kNoTags);
  library->derived.assign(library->ids.size(), false);
  std::map<Tags, std::uint32_t> tag_ids;
  ListClipsRequest list;
  list.page_size = 1000;
  do {
    if (cancelled && cancelled()) return Unavailable("cancelled");
    Result<ClipPage> page = repo.ListClips(list);
    if (!page.ok()) return page.status();
    for (const ClipInfo& info : page->clips) {
      auto at = std::lower_bound(library->ids.begin(), library->ids.end(), info.id);
      if (at == library->ids.end() || *at != info.id) continue;  // no signature with these settings
      const std::size_t i = static_cast<std::size_t>(at - library->ids.begin());
      auto [t, added] =
          tag_ids.try_emplace(info.tags, static_cast<std::uint32_t>(library->tag_sets.size()));
      if (added) library->tag_sets.push_back(info.tags);
      library->tag_set[i] = t->second;
      library->derived[i] = info.provenance && !info.provenance->parent_ids.empty();
    }
    list.page_token = page->next_page_token;
  } while (!list.page_token.empty());

  if (it == entries_.end() && entries_.size() >= kMaxEntries) {
    auto oldest = std::min_element(
        entries_.begin(), entries_.end(),
        [](const auto& a, const auto& b) { return a.second.built_order < b.second.built_order; });
    entries_.erase(oldest);
  }
  ++builds_;
  Entry& entry = entries_[key];
  entry.generation = generation;
  entry.repo_generation = *repo_generation;
  entry.built_order = builds_;
  entry.library = std::move(library);
  return entry.library;
}

std::uint64_t RankingCache::builds() const {
  std::lock_guard<std::mutex> lock(mu_);
  return builds_;
}

RankingCache::RankingCache(SearchOptions options) : config_(options) {}

RankingCache::~RankingCache() {
  stopping_ = true;
  std::vector<std::thread> workers;
  {
    std::lock_guard lock(ann_mu_);
    workers.swap(workers_);
  }
  for (auto& t : workers) t.join();
  if (!config_.persist) return;
  for (auto& [key, slot] : ann_) {
    // Best effort: an unsaved index is rebuilt or caught up from the log on the next start.
    if (slot.state == AnnSlot::State::kReady && !slot.base.empty() && slot.index->dirty())
      (void)slot.index->Save(slot.base);
  }
}

void RankingCache::LoadInBackground(CandidateStore& store, const SignatureSettings& settings,
                                    const std::string& base) {
  auto cancelled = [this] { return stopping_.load(); };
  Result<std::unique_ptr<AnnIndex>> index =
      base.empty() ? Result<std::unique_ptr<AnnIndex>>(NotFound("kept in memory only"))
                   : AnnIndex::Load(base, settings, config_.ann);
  if (index.ok()) {
    ann_loads_.fetch_add(1);
  } else {
    // Absent, damaged or made for another layout: build it from the signatures.
    index = AnnIndex::Build(store, settings, config_.ann, cancelled,
                            config_.persist ? base : std::string());
    if (index.ok()) {
      ann_builds_.fetch_add(1);
      // Not fatal: it is rebuilt next time.
      if (config_.persist && !base.empty()) (void)(*index)->Save(base);
    }
  }
  const std::uint64_t generation = generation_.load(std::memory_order_acquire);
  Status status = index.ok() ? Status::Ok() : index.status();
  if (index.ok()) {
    Result<std::size_t> caught = (*index)->CatchUp(store);
    if (!caught.ok()) status = caught.status();
    // A loaded index whose files lacked parts (an older format, a damaged file) derived them
    // in that catch-up: save them now, so the next start answers from the files at once.
    if (caught.ok() && config_.persist && !base.empty() && (*index)->dirty()) {
      (void)(*index)->Save(base);
    }
  }
  // The scans above freed hundreds of MB of row buffers at a million clips, which the heap
  // keeps (main.cc raises M_TRIM_THRESHOLD for uploads): hand them back once.
  malloc_trim(0);
  std::lock_guard lock(ann_mu_);
  AnnSlot& slot = ann_[settings.Key()];
  if (status.ok()) {
    slot.state = AnnSlot::State::kReady;
    slot.index = std::shared_ptr<AnnIndex>(std::move(*index));
    slot.generation = generation;
  } else {
    slot.state = AnnSlot::State::kFailed;
    slot.error = status;
  }
  ann_cv_.notify_all();
}

void RankingCache::DecideLocked(Repository& repo, const SignatureSettings& settings, AnnSlot& slot,
                                std::uint64_t generation) {
  if (slot.decided && slot.state != AnnSlot::State::kExact) return;
  if (slot.decided && slot.generation == generation) return;
  slot.decided = true;
  slot.generation = generation;
  slot.state = AnnSlot::State::kExact;
  // A repository without a file (PostgreSQL) gets an index in memory only: each replica builds
  // its own and catches up from the shared change log. A backend without a CandidateStore
  // stays exact.
  CandidateStore* store = repo.candidates();
  if (store == nullptr) return;
  slot.base = AnnIndex::BasePath(store->DatabasePath(), settings);
  std::error_code ec;
  bool large = !slot.base.empty() && std::filesystem::exists(slot.base + ".meta", ec);
  if (!large) {
    // Bounded: this runs before the daemon serves, and a full count of a million rows
    // takes over a second.
    const std::int64_t enough = std::max<std::int64_t>(config_.min_clips, 2);
    Result<std::int64_t> count = store->CountSignaturesUpTo(settings, enough);
    large = count.ok() && *count >= enough;
  }
  if (!large) return;
  slot.state = AnnSlot::State::kLoading;
  workers_.emplace_back(
      [this, store, settings, base = slot.base] { LoadInBackground(*store, settings, base); });
}

void RankingCache::Warm(Repository& repo, const SignatureSettings& settings) {
  std::lock_guard lock(ann_mu_);
  DecideLocked(repo, settings, ann_[settings.Key()], generation_.load(std::memory_order_acquire));
}

Result<SearchPlan> RankingCache::Plan(Repository& repo, const SignatureSettings& settings,
                                      const std::function<bool()>& cancelled) {
  const std::string key = settings.Key();
  std::shared_ptr<AnnIndex> index;
  const std::uint64_t generation = generation_.load(std::memory_order_acquire);
  auto repo_generation = repo.Generation();
  if (!repo_generation.ok()) return repo_generation.status();
  {
    std::unique_lock lock(ann_mu_);
    AnnSlot& slot = ann_[key];
    // A library that other replicas grow: decide again once it changed (the count is bounded
    // by CountSignaturesUpTo).
    if (slot.decided && slot.state == AnnSlot::State::kExact &&
        slot.repo_generation != *repo_generation) {
      slot.decided = false;
      slot.repo_generation = *repo_generation;
    }
    DecideLocked(repo, settings, slot, generation);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.wait_ms);
    while (slot.state == AnnSlot::State::kLoading) {
      if ((cancelled && cancelled()) || std::chrono::steady_clock::now() >= deadline) {
        return SearchPlan{SearchPath::kScan, nullptr};
      }
      ann_cv_.wait_for(lock, std::chrono::milliseconds(50));
    }
    if (slot.state == AnnSlot::State::kExact) return SearchPlan{};
    if (slot.state == AnnSlot::State::kFailed) return slot.error;
    index = slot.index;
    if (slot.generation == generation && slot.repo_generation == *repo_generation) {
      return SearchPlan{SearchPath::kIndex, index};
    }
  }
  // The library changed since the index last caught up: apply the logged changes.
  // kIndex implies the repository has a CandidateStore (DecideLocked).
  Result<std::size_t> caught = index->CatchUp(*repo.candidates());
  if (!caught.ok()) return caught.status();
  std::lock_guard lock(ann_mu_);
  AnnSlot& slot = ann_[key];
  if (slot.generation < generation) slot.generation = generation;
  if (slot.repo_generation < *repo_generation) slot.repo_generation = *repo_generation;
  return SearchPlan{SearchPath::kIndex, index};
}

}  // namespace motiondb::search
