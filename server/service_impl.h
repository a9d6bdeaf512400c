// The MotionDb service: thin adapters that decode a request, call the engine and the
// repository, and map the result's Status once (status_mapping.h). Every call is logged as one
// line (request id, method, status code, latency). Thread-safe: the repository is; the service
// holds immutable settings, an atomic request counter and the FindSimilar ranking cache
// (search/ranking_cache.h: mutex-guarded, invalidated by every change of the stored clips).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

#include "engine/bvh_reader.h"
#include "engine/parallel.h"
#include "motiondb/v1/motiondb.grpc.pb.h"
#include "search/ranking_cache.h"
#include "server/auth.h"
#include "server/blend_cache.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/signature_backfill.h"
#include "server/stream_watchdog.h"
#include "server/upload_memory.h"
#include "server/work_pool.h"
#include "storage/repository.h"

namespace motiondb::server {

struct ServiceLimits {
  std::int64_t max_message_bytes = 64ll << 20;  // also bounds every chunk and BVH reply
  std::int64_t max_clip_bytes = 512ll << 20;    // whole upload
  std::int64_t max_frames = 1'000'000;
  // UploadClips (batch_upload_handler.cc): a group holds at most this many clips and bytes.
  int max_batch_clips = 64;
  std::int64_t max_batch_bytes = 16ll << 20;  // as ServerConfig (config.h)
  int upload_threads = 0;  // workers beside the calling thread; 0 = cores - 1, at least 1
  // Threads that may parse and analyze one clip of UploadClip or Analyze (a large one; the
  // engine keeps a small one on its caller); 0 = one per core. UploadClips spreads its clips
  // over upload_threads instead, one thread a clip.
  int clip_threads = 0;
  // frames x channels of one clip (BvhLimits::max_values): refused at its Frames: line beyond.
  std::int64_t max_values = 64'000'000;
  // An upload stream with no message for this long is closed (stream_watchdog.h); 0 = never.
  std::chrono::milliseconds upload_idle_timeout{30'000};
  // What all uploads in progress may hold together (upload_memory.h); 0 = no limit.
  std::int64_t max_upload_memory_bytes = 4ll << 30;
  // Uploads this large or larger go to a spool file as they arrive (config.h); 0 = never.
  std::int64_t spool_min_bytes = 16ll << 20;
  std::string spool_dir = "/var/tmp";
};

class MotionDbService final : public ::motiondb::v1::MotionDb::Service {
 public:
  // repo and log must outlive the service. `search` says how FindSimilar chooses its path
  // (search/ranking_cache.h; the config's ann_* settings).
  MotionDbService(Repository& repo, Log& log, ServiceLimits limits,
                  search::SearchOptions search = {});

  using Ctx = grpc::ServerContext;
  grpc::Status UploadClip(Ctx* ctx, grpc::ServerReader<v1::UploadClipRequest>* reader,
                          v1::UploadClipResponse* response) override;
  grpc::Status UploadClips(
      Ctx* ctx,
      grpc::ServerReaderWriter<v1::UploadClipsResponse, v1::UploadClipsRequest>* stream) override;
  grpc::Status GetClip(Ctx* ctx, const v1::GetClipRequest* request,
                       v1::GetClipResponse* response) override;
  grpc::Status ListClips(Ctx* ctx, const v1::ListClipsRequest* request,
                         v1::ListClipsResponse* response) override;
  grpc::Status DeleteClip(Ctx* ctx, const v1::DeleteClipRequest* request,
                          v1::DeleteClipResponse* response) override;
  grpc::Status DownloadClip(Ctx* ctx, const v1::DownloadClipRequest* request,
                            grpc::ServerWriter<v1::DownloadClipResponse>* writer) override;
  grpc::Status Analyze(Ctx* ctx, grpc::ServerReader<v1::AnalyzeRequest>* reader,
                       v1::AnalyzeResponse* response) override;
  grpc::Status RecommendEdits(Ctx* ctx, const v1::RecommendEditsRequest* request,
                              v1::RecommendEditsResponse* response) override;
  grpc::Status FindSimilar(Ctx* ctx, const v1::FindSimilarRequest* request,
                           v1::FindSimilarResponse* response) override;
  grpc::Status Blend(Ctx* ctx, const v1::BlendRequest* request,
                     v1::BlendResponse* response) override;
  grpc::Status GetStats(Ctx* ctx, const v1::GetStatsRequest* request,
                        v1::GetStatsResponse* response) override;
  grpc::Status GetPoses(Ctx* ctx, const v1::GetPosesRequest* request,
                        v1::GetPosesResponse* response) override;

  // Every finished call is counted here too when set (metrics.h); must outlive the service.
  void set_metrics(Metrics* metrics) { metrics_ = metrics; }
  // Every call is checked against its required role (auth.h) when set; must outlive the
  // service. Unset: no token checks.
  void set_authorizer(const Authorizer* authorizer) { authorizer_ = authorizer; }

 private:
  // Runs body, logs one line for the call, turns an escaped exception into INTERNAL.
  // The caller's token must have RequiredRole(method) (or `needed`) when an authorizer is set.
  template <typename Body>
  grpc::Status Call(const char* method, Ctx* ctx, Body&& body);
  template <typename Body>
  grpc::Status Call(const char* method, Ctx* ctx, Role needed, Body&& body);
  // The reader's caps; with `hold`, the clip's motion is charged to it at its Frames: line (a
  // spooled one's fixed share, UploadMemory::kSpooledUploadBytes).
  BvhLimits ReaderLimits(UploadMemory::Hold* hold = nullptr, bool spooled = false) const;
  // Parses an upload's bytes into *clip (its motion charged to `hold`): `text`, or a spooled
  // upload's mapping, whose rows go to a MotionSpill in `spill_dir` (*spill) instead of
  // clip->motion.values, so that nothing of the clip's size is held in memory.
  grpc::Status ParseUpload(std::string_view text, const MappedFile* spooled,
                           const std::string& spill_dir, UploadMemory::Hold& hold,
                           const Parallelism& parallel, Clip* clip,
                           std::unique_ptr<MotionSpill>* spill) const;
  // An upload's steps after the bytes are read: validate the header, parse (its motion charged
  // to `hold`), analyze (stored signature and, for non-default settings, the extra one), both
  // on `parallel`'s threads. Fills clip; thread-safe. A spooled clip (clip.spooled_source) is
  // parsed from its mapping, and its rows are written to a MotionSpill in `spill_dir` and
  // analyzed from there: clip.clip then has no values.
  grpc::Status PrepareUpload(const v1::UploadHeader& header, NewClip& clip,
                             UploadMemory::Hold& hold, const Parallelism& parallel,
                             const std::string& spill_dir) const;
  // PrepareUpload and the name check (clip.id set; names are unique, clip_handle.h) while a
  // large source held in memory is written to storage on its own thread, into
  // clip.staged_source (Repository::StageSource), rather than after, inside the put. A clip
  // found bad stops that write; its staged file goes when the clip does.
  grpc::Status PrepareAndStage(const v1::UploadHeader& header, NewClip& clip,
                               UploadMemory::Hold& hold, const Parallelism& parallel,
                               const std::string& spill_dir) const;

  Repository& repo_;
  Log& log_;
  const ServiceLimits limits_;
  const std::chrono::steady_clock::time_point started_;
  std::atomic<std::uint64_t> next_request_id_{1};
  search::RankingCache ranking_;     // FindSimilar's paths and their state (search/)
  BlendCache blend_cache_;           // decoded clips and output buffers for Blend (blend_cache.h)
  WorkPool upload_pool_;             // parses and analyzes the clips of an UploadClips group
  const Parallelism clip_parallel_;  // one clip of UploadClip or Analyze
  StreamWatchdog watchdog_;          // closes idle upload streams
  UploadMemory upload_memory_;       // bounds what the busy ones hold together
  Metrics* metrics_ = nullptr;       // not owned; null when metrics are off
  const Authorizer* authorizer_ = nullptr;  // not owned; null: no token checks
  // Last member: its thread stops (and joins) before everything above is destroyed.
  SignatureBackfill backfill_;  // signatures of the current default settings, for old clips
};

}  // namespace motiondb::server
