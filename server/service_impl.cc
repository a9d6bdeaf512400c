#include "server/service_impl.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "server/service_support.h"

namespace motiondb::server {

namespace {
// The candidate index's background events as log lines (event "candidate_index").
search::SearchOptions WithIndexLog(search::SearchOptions search, Log& log) {
  search.on_event = [&log](const search::IndexEvent& e) {
    LogFields fields = {{"state", e.what},
                        {"settings", e.settings},
                        {"clips", e.clips},
                        {"seconds", std::round(e.seconds * 1000.0) / 1000.0}};
    if (!e.detail.empty()) fields.emplace_back("detail", e.detail);
    if (e.what == "failed") {
      log.Error("candidate_index", fields);
    } else if (e.what == "behind_log") {
      log.Warn("candidate_index", fields);
    } else {
      log.Info("candidate_index", fields);
    }
  };
  return search;
}
}  // namespace

MotionDbService::MotionDbService(Repository& repo, Log& log, ServiceLimits limits,
                                 search::SearchOptions search)
    : repo_(repo),
      log_(log),
      limits_(limits),
      started_(std::chrono::steady_clock::now()),
      ranking_(WithIndexLog(std::move(search), log)),
      upload_pool_(limits.upload_threads > 0
                       ? limits.upload_threads
                       // The calling gRPC thread works too: cores - 1 workers fill the cores.
                       : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1)),
      clip_parallel_{limits.clip_threads > 0
                         ? limits.clip_threads
                         : std::max(1, static_cast<int>(std::thread::hardware_concurrency()))},
      watchdog_(limits.upload_idle_timeout),
      upload_memory_(limits.max_upload_memory_bytes),
      backfill_(repo, log, [this] { ranking_.Invalidate(); }) {
  // A large library's candidate index loads in the background while the daemon serves.
  ranking_.Warm(repo_);
}

BvhLimits MotionDbService::ReaderLimits(UploadMemory::Hold* hold, bool spooled) const {
  BvhLimits l;
  l.max_bytes = static_cast<std::size_t>(limits_.max_clip_bytes);
  l.max_frames = limits_.max_frames;
  l.max_values = limits_.max_values;
  if (hold != nullptr) {
    l.admit_values = [hold, spooled](long long values) { return hold->AddValues(values, spooled); };
  }
  return l;
}

grpc::Status MotionDbService::GetStats(Ctx* ctx, const v1::GetStatsRequest*,
                                       v1::GetStatsResponse* response) {
  return Call("GetStats", ctx, [&]() -> grpc::Status {
    auto stats = repo_.GetStats();
    if (!stats.ok()) return ToGrpcStatus(stats.status());
    response->set_clips(stats->clips);
    response->set_frames(stats->total_frames);
    response->set_skeletons(stats->skeletons);
    response->set_database_bytes(stats->database_bytes);
    response->set_uptime_seconds(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
    response->set_version(MOTIONDB_VERSION);
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
