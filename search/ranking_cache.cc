#include "search/ranking_cache.h"

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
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

namespace {

// hostname-pid-random: a position name for a process that was given none.
std::string MakeReplicaName() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::strcpy(host, "replica");
  std::random_device rd;
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "-%d-%08x", static_cast<int>(::getpid()), rd());
  return std::string(host) + suffix;
}

}  // namespace

RankingCache::RankingCache(SearchOptions options)
    : config_(std::move(options)),
      replica_(config_.replica.empty() ? MakeReplicaName() : config_.replica),
      last_save_(std::chrono::steady_clock::now()) {}

RankingCache::~RankingCache() {
  {
    std::lock_guard lock(ann_mu_);
    stopping_ = true;
  }
  ann_cv_.notify_all();
  if (poller_.joinable()) poller_.join();
  std::vector<std::thread> workers;
  {
    std::lock_guard lock(ann_mu_);
    workers.swap(workers_);
  }
  for (auto& t : workers) t.join();
  if (config_.persist) {
    for (auto& [key, slot] : ann_) {
      // Best effort: an unsaved index is rebuilt or caught up from the log on the next start.
      if (slot.state == AnnSlot::State::kReady && !slot.base.empty() && slot.index->dirty())
        (void)slot.index->Save(slot.base);
    }
  }
  // The position the next start resumes from (the files just saved).
  if (repo_ != nullptr && repo_->candidates() != nullptr &&
      repo_->candidates()->KeepsReplicaPositions()) {
    RecordPosition(*repo_->candidates(), /*force=*/true);
  }
}

std::string RankingCache::IndexBase(CandidateStore& store,
                                    const SignatureSettings& settings) const {
  if (config_.index_dir.empty()) return AnnIndex::BasePath(store.DatabasePath(), settings);
  const std::string library = store.LibraryId();
  if (library.empty()) return AnnIndex::BasePath(store.DatabasePath(), settings);
  return AnnIndex::BasePath(
      (std::filesystem::path(config_.index_dir) / ("library-" + library)).string(), settings);
}

std::optional<std::optional<std::int64_t>> RankingCache::PositionLocked() const {
  bool any = false, hold = false;
  std::int64_t least = std::numeric_limits<std::int64_t>::max();
  for (const auto& [key, slot] : ann_) {
    if (slot.state == AnnSlot::State::kLoading) {
      any = hold = true;
    } else if (slot.state == AnnSlot::State::kReady) {
      any = true;
      // Persisted: a restart resumes from the files; in memory only: from where it is now.
      const bool persisted = config_.persist && !slot.base.empty();
      const std::int64_t at = persisted ? slot.index->saved_seq() : slot.index->seq();
      if (at < 0) {
        hold = true;
      } else {
        least = std::min(least, at);
      }
    }
  }
  if (!any) return std::nullopt;
  if (hold) return std::optional<std::int64_t>();
  return std::optional<std::int64_t>(least);
}

void RankingCache::RecordPosition(CandidateStore& store, bool force) {
  std::lock_guard serial(poll_mu_);
  std::optional<std::optional<std::int64_t>> position;
  {
    std::lock_guard lock(ann_mu_);
    position = PositionLocked();
  }
  if (!position) return;  // no index: nothing of the log is needed
  const auto now = std::chrono::steady_clock::now();
  // Refreshed well within the stale timeout even when it does not move.
  const auto heartbeat = std::chrono::seconds(std::clamp(config_.stale_seconds / 4, 1, 30));
  if (!force && recorded_ == position && now - last_record_ < heartbeat) return;
  if (!store.RecordReplicaPosition(replica_, *position).ok()) return;  // tried again next round
  recorded_ = position;
  last_record_ = now;
  (void)store.PruneFeatureChanges(std::chrono::seconds(config_.stale_seconds));
}

void RankingCache::PollOnce() {
  struct Ready {
    std::string key;
    std::shared_ptr<AnnIndex> index;
    std::int64_t repo_generation;
    std::string base;
  };
  std::vector<Ready> ready;
  Repository* repo = nullptr;
  {
    std::lock_guard lock(ann_mu_);
    repo = repo_;
    for (const auto& [key, slot] : ann_) {
      if (slot.state == AnnSlot::State::kReady) {
        ready.push_back({key, slot.index, slot.repo_generation, slot.base});
      }
    }
  }
  if (repo == nullptr || repo->candidates() == nullptr) return;
  CandidateStore& store = *repo->candidates();
  // Other processes' writes: catch up once the shared generation moved.
  Result<std::int64_t> generation = repo->Generation();
  for (const Ready& r : ready) {
    if (!generation.ok() || r.repo_generation == *generation) continue;
    Result<std::size_t> caught = r.index->CatchUp(store);
    std::lock_guard lock(ann_mu_);
    AnnSlot& slot = ann_[r.key];
    if (slot.index != r.index || slot.state != AnnSlot::State::kReady) continue;
    if (caught.ok()) {
      slot.repo_generation = std::max(slot.repo_generation, *generation);
    } else if (r.index->behind_log()) {
      // Taken for dead and pruned past: the changes in between are gone. Rebuild; queries are
      // answered by the scan path meanwhile.
      ann_behind_log_.fetch_add(1);
      if (config_.on_event) {
        config_.on_event({"behind_log", r.key, r.index->size(), 0, caught.status().message()});
      }
      StartLoadLocked(store, slot.settings, slot, /*rebuild=*/true);
    }
  }
  const auto now = std::chrono::steady_clock::now();
  bool save = false;
  {
    std::lock_guard serial(poll_mu_);
    // Only where the log is pruned (replicas): a single SQLite process keeps the whole log and
    // saves at exit, so its queries never wait for a save.
    if (store.KeepsReplicaPositions() && config_.persist && config_.save_seconds > 0 &&
        now - last_save_ >= std::chrono::seconds(config_.save_seconds)) {
      last_save_ = now;
      save = true;
    }
  }
  if (save) {
    for (const Ready& r : ready) {
      if (!r.base.empty() && r.index->dirty() && !r.index->behind_log()) {
        (void)r.index->Save(r.base);  // best effort: the log still holds what it lacks
      }
    }
  }
  if (store.KeepsReplicaPositions()) RecordPosition(store, /*force=*/false);
}

void RankingCache::PollLoop() {
  std::unique_lock lock(ann_mu_);
  while (!stopping_) {
    ann_cv_.wait_for(lock, std::chrono::milliseconds(config_.poll_ms > 0 ? config_.poll_ms : 1000),
                     [this] { return stopping_.load(); });
    if (stopping_) break;
    lock.unlock();
    PollOnce();
    lock.lock();
  }
}

void RankingCache::StartLoadLocked(CandidateStore& store, const SignatureSettings& settings,
                                   AnnSlot& slot, bool rebuild) {
  slot.state = AnnSlot::State::kLoading;
  slot.settings = settings;
  std::error_code ec;
  slot.from_files =
      !rebuild && !slot.base.empty() && std::filesystem::exists(slot.base + ".meta", ec);
  workers_.emplace_back([this, &store, settings, base = slot.base, rebuild] {
    LoadInBackground(store, settings, base, rebuild);
  });
  // With poll_ms 0 queries check for changes themselves; the thread still saves and keeps the
  // position fresh (every second).
  if (!poller_.joinable()) poller_ = std::thread([this] { PollLoop(); });
}

void RankingCache::LoadInBackground(CandidateStore& store, const SignatureSettings& settings,
                                    const std::string& base, bool rebuild) {
  auto cancelled = [this] { return stopping_.load(); };
  const auto started = std::chrono::steady_clock::now();
  auto event = [&](const char* what, std::size_t clips, const std::string& detail) {
    if (!config_.on_event) return;
    config_.on_event(
        {what, settings.Key(), clips,
         std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(),
         detail});
  };
  bool built_one = false;
  if (!config_.index_dir.empty()) {
    std::error_code ec;  // a folder that cannot be made fails the build with the reason
    std::filesystem::create_directories(config_.index_dir, ec);
  }
  // Hold the change log where it is before reading anything: pruning cannot pass the snapshot
  // loaded below or the one a build scans from.
  if (store.KeepsReplicaPositions()) RecordPosition(store, /*force=*/true);
  auto build = [&]() {
    Result<std::unique_ptr<AnnIndex>> built = AnnIndex::Build(
        store, settings, config_.ann, cancelled, config_.persist ? base : std::string());
    if (built.ok()) {
      ann_builds_.fetch_add(1);
      built_one = true;
      // Not fatal: it is rebuilt next time.
      if (config_.persist && !base.empty()) (void)(*built)->Save(base);
    }
    return built;
  };
  Result<std::unique_ptr<AnnIndex>> index =
      base.empty() || rebuild
          ? Result<std::unique_ptr<AnnIndex>>(NotFound("kept in memory only, or rebuilt"))
          : AnnIndex::Load(base, settings, config_.ann);
  if (index.ok()) {
    ann_loads_.fetch_add(1);
  } else {
    // Absent, damaged or made for another layout: build it from the signatures.
    index = build();
  }
  const std::uint64_t generation = generation_.load(std::memory_order_acquire);
  Status status = index.ok() ? Status::Ok() : index.status();
  if (index.ok()) {
    Result<std::size_t> caught = (*index)->CatchUp(store);
    if (!caught.ok() && (*index)->behind_log()) {
      // The files are older than the pruned log: the changes since are gone.
      ann_behind_log_.fetch_add(1);
      event("behind_log", (*index)->size(), caught.status().message());
      index = build();
      caught = index.ok() ? (*index)->CatchUp(store) : Result<std::size_t>(index.status());
    }
    if (!caught.ok()) status = caught.status();
    // A loaded index whose files lacked parts (an older format, a damaged file) derived them
    // in that catch-up: save them now, so the next start answers from the files at once. Not
    // on replicas: their periodic save follows, and a save at a million clips would delay the
    // first indexed answer by seconds.
    if (caught.ok() && config_.persist && !base.empty() && (*index)->dirty() &&
        !store.KeepsReplicaPositions()) {
      (void)(*index)->Save(base);
    }
  }
  // The scans above freed hundreds of MB of row buffers at a million clips, which the heap
  // keeps (main.cc raises M_TRIM_THRESHOLD for uploads): hand them back once.
  malloc_trim(0);
  if (status.ok()) {
    event(built_one ? "built" : "loaded", (*index)->size(), "");
  } else if (!stopping_) {
    event("failed", 0, status.message());
  }
  std::lock_guard lock(ann_mu_);
  AnnSlot& slot = ann_[settings.Key()];
  if (status.ok()) {
    slot.state = AnnSlot::State::kReady;
    slot.repo_generation = -1;  // the next poll catches up with what came meanwhile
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
  repo_ = &repo;
  slot.base = IndexBase(*store, settings);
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
  StartLoadLocked(*store, settings, slot, /*rebuild=*/false);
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
  if (config_.poll_ms > 0) {
    // Other processes' writes are the background thread's (PollOnce): a ready index with no
    // change of this process since its last catch-up answers without a database read.
    std::lock_guard lock(ann_mu_);
    auto it = ann_.find(key);
    if (it != ann_.end() && it->second.decided && it->second.state == AnnSlot::State::kReady &&
        it->second.generation == generation && poller_.joinable()) {
      return SearchPlan{SearchPath::kIndex, it->second.index};
    }
  }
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
        std::chrono::steady_clock::now() +
        std::chrono::milliseconds(slot.from_files ? config_.load_wait_ms : config_.wait_ms);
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
  if (!caught.ok() && index->behind_log()) {
    // Pruned past (this process was taken for dead): rebuild, and scan meanwhile.
    std::lock_guard lock(ann_mu_);
    AnnSlot& slot = ann_[key];
    if (slot.index == index && slot.state == AnnSlot::State::kReady) {
      ann_behind_log_.fetch_add(1);
      if (config_.on_event) {
        config_.on_event({"behind_log", key, index->size(), 0, caught.status().message()});
      }
      StartLoadLocked(*repo.candidates(), settings, slot, /*rebuild=*/true);
    }
    return SearchPlan{SearchPath::kScan, nullptr};
  }
  if (!caught.ok()) return caught.status();
  std::lock_guard lock(ann_mu_);
  AnnSlot& slot = ann_[key];
  if (slot.generation < generation) slot.generation = generation;
  if (slot.repo_generation < *repo_generation) slot.repo_generation = *repo_generation;
  return SearchPlan{SearchPath::kIndex, index};
}

}  // namespace motiondb::search
