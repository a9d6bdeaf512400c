#include "server/service_support.h"

#include <algorithm>
#include <thread>

namespace motiondb::server {

grpc::Status Cancelled(grpc::ServerContext* ctx) {
  if (ctx->deadline() <= std::chrono::system_clock::now()) {
    return GrpcError(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded");
  }
  return GrpcError(grpc::StatusCode::CANCELLED, "cancelled by the client");
}

bool CallCut(grpc::ServerContext* ctx) {
  return ctx->IsCancelled() || ctx->deadline() <= std::chrono::system_clock::now();
}

bool StreamEndedCut(grpc::ServerContext* ctx, const ClipBytes& bytes) {
  if (CallCut(ctx)) return true;
  if (bytes.declared() == 0 || bytes.size() >= bytes.declared()) return false;
  for (const auto until = std::chrono::steady_clock::now() + kCutNoticeWait;
       std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (CallCut(ctx)) return true;
  }
  return false;
}

CancelCheck CancelCheckOf(grpc::ServerContext* ctx) {
  return [ctx] { return CallCut(ctx); };
}

CancelCheck ReadCancelCheckOf(grpc::ServerContext* ctx) {
  const auto deadline = ctx->deadline();
  return [ctx, deadline, next = std::chrono::steady_clock::now() + kReadCancelPoll]() mutable {
    if (deadline <= std::chrono::system_clock::now()) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now < next) return false;
    next = now + kReadCancelPoll;
    return ctx->IsCancelled();
  };
}

grpc::Status WriteStatus(grpc::ServerContext* ctx, const Status& status, std::string_view context) {
  if (status.code() == StatusCode::kCancelled) return Cancelled(ctx);
  return ToGrpcStatus(status, context);
}

namespace {

grpc::Status ClipTooLarge(std::int64_t max_bytes) {
  return GrpcError(
      grpc::StatusCode::RESOURCE_EXHAUSTED,
      "clip larger than the server's max_clip_bytes (" + std::to_string(max_bytes) + " bytes)");
}

}  // namespace

grpc::Status AdmitChunk(const ClipBytes& bytes, std::size_t chunk_bytes, std::int64_t max_bytes,
                        UploadMemory::Hold& hold) {
  if (bytes.declared() > 0 && bytes.size() + chunk_bytes > bytes.declared()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                     "the chunks hold more than the header's size_bytes (" +
                         std::to_string(bytes.declared()) + " bytes)");
  }
  if (static_cast<std::int64_t>(bytes.size() + chunk_bytes) > max_bytes) {
    return ClipTooLarge(max_bytes);
  }
  if (Status held = hold.Add(static_cast<std::int64_t>(chunk_bytes)); !held.ok()) {
    return GrpcError(grpc::StatusCode::RESOURCE_EXHAUSTED, held.message());
  }
  return grpc::Status::OK;
}

grpc::Status DeclareClipSize(std::int64_t size_bytes, std::int64_t max_bytes,
                             UploadMemory::Hold& hold, ClipBytes& bytes) {
  if (size_bytes < 0) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                     "size_bytes must be >= 0 (0 = not said), got " + std::to_string(size_bytes));
  }
  if (size_bytes == 0) return grpc::Status::OK;
  if (size_bytes > max_bytes) return ClipTooLarge(max_bytes);
  // Checked, not charged: the chunks are charged as they arrive (UploadMemory::Hold::WouldFit).
  if (Status room = hold.WouldFit(size_bytes); !room.ok()) {
    return GrpcError(grpc::StatusCode::RESOURCE_EXHAUSTED, room.message());
  }
  bytes.Declare(static_cast<std::size_t>(size_bytes));
  return grpc::Status::OK;
}

grpc::Status CheckClipBytes(const ClipBytes& bytes) {
  if (bytes.empty()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "no clip bytes after the header");
  }
  if (bytes.declared() > 0 && bytes.size() != bytes.declared()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                     "the chunks hold " + std::to_string(bytes.size()) +
                         " bytes, not the header's size_bytes (" +
                         std::to_string(bytes.declared()) + ")");
  }
  return grpc::Status::OK;
}

grpc::Status KeepChunk(ClipBytes& bytes, std::string& chunk, Repository& repo,
                       const ServiceLimits& limits) {
  const auto min = static_cast<std::size_t>(std::max<std::int64_t>(limits.spool_min_bytes, 0));
  if (!bytes.spooled() && min > 0 &&
      (bytes.declared() >= min || bytes.size() + chunk.size() >= min)) {
    auto spool = repo.SpoolSource(limits.spool_dir);
    Status moved = spool.ok() ? bytes.SpoolInto(std::move(spool).value()) : spool.status();
    if (!moved.ok()) return ToGrpcStatus(moved, "spooling the upload");
  }
  if (Status kept = bytes.Add(chunk); !kept.ok()) return ToGrpcStatus(kept, "spooling the upload");
  return grpc::Status::OK;
}

grpc::Status TakeReceived(ClipBytes& bytes, ReceivedClip* out) {
  if (!bytes.spooled()) {
    out->bytes = bytes.Take();
    return grpc::Status::OK;
  }
  auto spool = bytes.TakeSpool();
  if (!spool.ok()) return ToGrpcStatus(spool.status(), "spooling the upload");
  out->spool = std::move(spool).value();
  return grpc::Status::OK;
}

std::string KeepReceived(ReceivedClip received, NewClip& clip) {
  clip.source = std::move(received.bytes);
  if (!received.spool) return {};
  std::string dir = received.spool->dir();
  clip.spooled_source = &received.spool->mapped();
  clip.staged_source = std::move(received.spool);
  return dir;
}

std::string ContentIdOfSpool(const MappedFile& file) {
  constexpr std::size_t kPiece = std::size_t{8} << 20;
  const std::string_view all = file.bytes();
  ContentHasher hasher;
  for (std::size_t at = 0; at < all.size(); at += kPiece) {
    const std::string_view piece = all.substr(at, kPiece);
    hasher.Update(piece);
    file.Release(piece.data(), piece.data() + piece.size());
  }
  return hasher.Finish();
}

grpc::Status StreamCut(grpc::ServerContext* ctx, const StreamWatchdog::Watch& watch,
                       const StreamWatchdog& watchdog) {
  if (watch.expired()) {
    const auto ms = watchdog.idle_timeout().count();
    return GrpcError(grpc::StatusCode::CANCELLED,
                     "closed by the server: no message for " + std::to_string(ms / 1000) + "." +
                         std::to_string(ms % 1000 / 100) + " s (upload_idle_timeout_seconds)");
  }
  return Cancelled(ctx);
}

bool IsDefault(const AnalysisOptions& o) {
  const AnalysisOptions d;
  return o.energy.mode == d.energy.mode && o.energy.normalization == d.energy.normalization &&
         o.grouping.clusters == d.grouping.clusters;
}

SignatureSettings SettingsOf(const AnalysisOptions& o) {
  SignatureSettings s;
  s.mode = o.energy.mode;
  s.normalization = o.energy.normalization;
  s.requested_clusters = o.grouping.clusters;
  return s;
}

std::string RequestId(grpc::ServerContext* ctx, std::uint64_t fallback) {
  const auto& md = ctx->client_metadata();
  auto it = md.find("x-request-id");
  if (it != md.end() && !it->second.empty() && it->second.size() <= 64) {
    std::string id(it->second.data(), it->second.size());
    const bool printable =
        std::all_of(id.begin(), id.end(), [](char c) { return c > ' ' && c < 127 && c != '"'; });
    if (printable) return id;
  }
  return std::to_string(fallback);
}

AuthDecision CheckCaller(const Authorizer* authorizer, grpc::ServerContext* ctx,
                         std::string_view method, Role needed) {
  if (authorizer == nullptr || !authorizer->enabled()) return AuthDecision{};
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  std::optional<std::string_view> value;
  if (it != md.end()) value = std::string_view(it->second.data(), it->second.size());
  return authorizer->Check(value, method, needed);
}

}  // namespace motiondb::server
