// What every MotionDbService handler shares: the Call wrapper (request id, one log line per
// call, exceptions turned into INTERNAL), the header-then-chunks stream reader, and small
// conversions. Private to server/: included by the handler files only.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <string>

#include "engine/signature.h"
#include "server/clip_bytes.h"
#include "server/proto_convert.h"
#include "server/service_impl.h"
#include "server/status_mapping.h"
#include "server/stream_watchdog.h"
#include "server/upload_memory.h"
#include "storage/content_id.h"

namespace motiondb::server {

constexpr std::int64_t kDefaultChunkBytes = 1 << 20;
// DownloadClipRequest.chunk_bytes below this is raised to it (proto comment).
constexpr std::int64_t kMinDownloadChunkBytes = 64 << 10;
// ListClipsRequest.tags: at most this many filters, the most tags a clip can have (proto).
constexpr std::size_t kMaxTagFilters = kMaxTagsPerClip;
constexpr int kDefaultSimilarLimit = 10;
constexpr int kMaxSimilarLimit = 1000;
constexpr int kDefaultBlendWindow = 10;
// Room left in a message for everything but the payload (field tags, ClipInfo, ...).
constexpr std::int64_t kMessageOverheadBytes = 64 << 10;

// CANCELLED, or DEADLINE_EXCEEDED when the client's deadline has passed.
grpc::Status Cancelled(grpc::ServerContext* ctx);
// True once the client has gone or the call's deadline has passed. After a stream's Read()
// returned false, IsCancelled alone can still be false for a stream its deadline cut (the
// cancellation is noticed a moment later), and the bytes read so far would be taken for the
// whole clip.
bool CallCut(grpc::ServerContext* ctx);
// CallCut for a stream whose Read() returned false: also true when the clip's chunks stop short
// of a declared size (UploadHeader.size_bytes) and the call is seen cut within
// kCutNoticeWait: a client that cut its stream never meant those bytes to be the clip.
constexpr std::chrono::milliseconds kCutNoticeWait{200};
bool StreamEndedCut(grpc::ServerContext* ctx, const ClipBytes& bytes);
// The storage write's CancelCheck for this call (storage/repository.h): true once the client
// has gone or the call's deadline has passed.
CancelCheck CancelCheckOf(grpc::ServerContext* ctx);
// The same for a read that is short unless it scans or waits (FindSimilar): the deadline, a
// clock read, every time; whether the client has gone at most once per kReadCancelPoll.
// IsCancelled on the synchronous API polls the call's completion queue (a syscall and a lock):
// asked twice it was ~15 % of an indexed FindSimilar's time at a million clips.
constexpr std::chrono::milliseconds kReadCancelPoll{2};
CancelCheck ReadCancelCheckOf(grpc::ServerContext* ctx);
// ToGrpcStatus of a storage write's status, but Cancelled(ctx) (CANCELLED or
// DEADLINE_EXCEEDED) when the write was withdrawn by CancelCheckOf(ctx).
grpc::Status WriteStatus(grpc::ServerContext* ctx, const Status& status,
                         std::string_view context = {});
// True when o is the default analysis (the signature every upload stores).
bool IsDefault(const AnalysisOptions& o);
SignatureSettings SettingsOf(const AnalysisOptions& o);
// The client's x-request-id when it is short and printable, else fallback.
std::string RequestId(grpc::ServerContext* ctx, std::uint64_t fallback);

// CANCELLED "closed by the server: no message for N s" for a stream the watchdog closed, else
// Cancelled(ctx).
grpc::Status StreamCut(grpc::ServerContext* ctx, const StreamWatchdog::Watch& watch,
                       const StreamWatchdog& watchdog);

// Whether an upload holding `bytes` may keep a chunk of `chunk_bytes` more: within max_bytes
// (max_clip_bytes) and charged to `hold` (the daemon's upload budget, upload_memory.h);
// RESOURCE_EXHAUSTED, nothing charged, otherwise; INVALID_ARGUMENT past a declared size
// (DeclareClipSize).
grpc::Status AdmitChunk(const ClipBytes& bytes, std::size_t chunk_bytes, std::int64_t max_bytes,
                        UploadMemory::Hold& hold);
// The header's size_bytes (0 = not said: nothing to do): RESOURCE_EXHAUSTED before any chunk
// is read when it is past max_bytes or the upload budget has no room for it now (nothing is
// charged: the chunks are, as they arrive), else declared to `bytes`. INVALID_ARGUMENT when
// negative.
grpc::Status DeclareClipSize(std::int64_t size_bytes, std::int64_t max_bytes,
                             UploadMemory::Hold& hold, ClipBytes& bytes);
// At the end of a clip's chunks: INVALID_ARGUMENT when there were none, or when they hold fewer
// bytes than a declared size.
grpc::Status CheckClipBytes(const ClipBytes& bytes);

// Keeps one chunk of an upload (ClipBytes::Add). An upload that says it is, or grows to,
// limits.spool_min_bytes or more is moved to a spool file first (Repository::SpoolSource). Its
// bytes stay charged to its hold (AdmitChunk): the budget bounds what uploads in progress keep,
// in memory or in a spool, so that streams cannot fill the disk either. A full disk is
// RESOURCE_EXHAUSTED, another I/O error UNAVAILABLE.
grpc::Status KeepChunk(ClipBytes& bytes, std::string& chunk, Repository& repo,
                       const ServiceLimits& limits);

// An upload's bytes once its stream has ended: in memory, or in a finished spool (mapped).
struct ReceivedClip {
  std::string bytes;
  std::unique_ptr<SourceSpool> spool;
  std::string_view view() const { return spool ? spool->bytes() : std::string_view(bytes); }
  const MappedFile* mapped() const { return spool ? &spool->mapped() : nullptr; }
};
// The bytes kept so far, taken out of `bytes` (ClipBytes::Take or TakeSpool).
grpc::Status TakeReceived(ClipBytes& bytes, ReceivedClip* out);
// Moves an upload's bytes into the clip to store: a spooled one becomes its spooled_source and
// staged_source (on SQLite its put renames the spool into place). Returns the folder its
// parse may write its rows to (PrepareUpload), "" for bytes in memory.
std::string KeepReceived(ReceivedClip received, NewClip& clip);
// ContentId of a spooled source, its pages given back as they are hashed.
std::string ContentIdOfSpool(const MappedFile& file);

// Reads a header-then-chunks stream (UploadClip, Analyze). The total is capped at
// limits.max_clip_bytes, and every chunk is charged to `hold` before it is kept
// (RESOURCE_EXHAUSTED past the daemon's max_upload_memory_bytes, upload_memory.h); a large
// upload goes to a spool file (KeepChunk). A stream idle for the watchdog's timeout is closed
// (stream_watchdog.h); a stream cut by the client, its deadline or the watchdog is CANCELLED /
// DEADLINE_EXCEEDED, never taken for a short or empty one. With a `hasher`, every chunk is
// hashed as it arrives (ContentId of the clip, while the client sends the next chunk).
template <typename Request, typename Header>
grpc::Status ReadClipStream(grpc::ServerContext* ctx, grpc::ServerReaderInterface<Request>* reader,
                            StreamWatchdog& watchdog, Repository& repo, const ServiceLimits& limits,
                            UploadMemory::Hold& hold, Header* header, ReceivedClip* received,
                            ContentHasher* hasher = nullptr) {
  const std::int64_t max_bytes = limits.max_clip_bytes;
  StreamWatchdog::Watch watch(watchdog, ctx);
  Request msg;
  if (!reader->Read(&msg)) {
    if (CallCut(ctx)) return StreamCut(ctx, watch, watchdog);
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "empty stream: expected a header first");
  }
  watch.Touch();
  if (!msg.has_header()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                     msg.has_chunk() ? "the first message must be a header, not a chunk"
                                     : "the first message has neither a header nor a chunk");
  }
  *header = msg.header();
  ClipBytes chunks;
  if (grpc::Status declared = DeclareClipSize(header->size_bytes(), max_bytes, hold, chunks);
      !declared.ok()) {
    return declared;
  }
  // The idle clock runs only while the server waits in Read: the time it spends keeping a
  // chunk is not the client's silence.
  for (watch.Touch(); reader->Read(&msg); watch.Touch()) {
    if (CallCut(ctx)) return StreamCut(ctx, watch, watchdog);
    if (!msg.has_chunk()) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       msg.has_header() ? "only chunks may follow the header (got a second header)"
                                        : "a message with neither a header nor a chunk");
    }
    if (grpc::Status admitted = AdmitChunk(chunks, msg.chunk().size(), max_bytes, hold);
        !admitted.ok()) {
      return admitted;
    }
    if (hasher != nullptr) hasher->Update(msg.chunk());
    if (grpc::Status kept = KeepChunk(chunks, *msg.mutable_chunk(), repo, limits); !kept.ok()) {
      return kept;
    }
  }
  // Read() also ends when the call is cancelled (client gone, deadline, shutdown past its
  // grace, the watchdog): the bytes so far are a prefix, never to be taken for the whole clip.
  if (StreamEndedCut(ctx, chunks)) return StreamCut(ctx, watch, watchdog);
  if (grpc::Status complete = CheckClipBytes(chunks); !complete.ok()) return complete;
  return TakeReceived(chunks, received);
}

// The authorizer's decision for this call from its "authorization" metadata (allowed when
// authorizer is null: no token checks).
AuthDecision CheckCaller(const Authorizer* authorizer, grpc::ServerContext* ctx,
                         std::string_view method, Role needed);

template <typename Body>
grpc::Status MotionDbService::Call(const char* method, Ctx* ctx, Body&& body) {
  return Call(method, ctx, RequiredRole(method), std::forward<Body>(body));
}

template <typename Body>
grpc::Status MotionDbService::Call(const char* method, Ctx* ctx, Role needed, Body&& body) {
  const auto start = std::chrono::steady_clock::now();
  const std::string id = RequestId(ctx, next_request_id_.fetch_add(1));
  ctx->AddInitialMetadata("x-request-id", id);
  // Checked before the body reads anything (a refused upload streams nothing into memory).
  const AuthDecision auth = CheckCaller(authorizer_, ctx, method, needed);
  grpc::Status status = auth.status;
  if (status.ok()) {
    try {
      status = body();
    } catch (const std::exception& e) {
      // The engine and storage return errors as values; this catches what escapes from the
      // standard library (bad_alloc) so one bad request cannot take the daemon down.
      status = GrpcError(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
    } catch (...) {
      status = GrpcError(grpc::StatusCode::INTERNAL, "internal error");
    }
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  LogFields fields = {{"id", id},
                      {"method", method},
                      {"code", GrpcCodeName(status.error_code())},
                      {"latency_ms", std::round(ms * 1000.0) / 1000.0},
                      {"peer", ctx->peer()}};
  if (!auth.token_name.empty()) fields.emplace_back("token", auth.token_name);  // never the secret
  if (!status.ok()) fields.emplace_back("error", status.error_message());
  const bool server_fault = status.error_code() == grpc::StatusCode::INTERNAL ||
                            status.error_code() == grpc::StatusCode::UNKNOWN ||
                            status.error_code() == grpc::StatusCode::DATA_LOSS;
  log_.Event(server_fault ? spdlog::level::err : spdlog::level::info, "call", fields);
  if (metrics_) metrics_->ObserveCall(method, GrpcCodeName(status.error_code()), ms / 1000.0);
  return status;
}

}  // namespace motiondb::server
