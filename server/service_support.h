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
#include "server/proto_convert.h"
#include "server/service_impl.h"
#include "server/status_mapping.h"

namespace motiondb::server {

constexpr std::int64_t kDefaultChunkBytes = 1 << 20;
constexpr int kDefaultSimilarLimit = 10;
constexpr int kMaxSimilarLimit = 1000;
constexpr int kDefaultBlendWindow = 10;
// Room left in a message for everything but the payload (field tags, ClipInfo, ...).
constexpr std::int64_t kMessageOverheadBytes = 64 << 10;

// CANCELLED, or DEADLINE_EXCEEDED when the client's deadline has passed.
grpc::Status Cancelled(grpc::ServerContext* ctx);
// True when o is the default analysis (the signature every upload stores).
bool IsDefault(const AnalysisOptions& o);
SignatureSettings SettingsOf(const AnalysisOptions& o);
// The client's x-request-id when it is short and printable, else fallback.
std::string RequestId(grpc::ServerContext* ctx, std::uint64_t fallback);

// Reads a header-then-chunks stream (UploadClip, Analyze). The total is capped at max_bytes.
template <typename Request, typename Header>
grpc::Status ReadClipStream(grpc::ServerContext* ctx, grpc::ServerReaderInterface<Request>* reader,
                            std::int64_t max_bytes, Header* header, std::string* bytes) {
  Request msg;
  if (!reader->Read(&msg)) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "empty stream: expected a header first");
  }
  if (!msg.has_header()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                     "the first message must be a header, not a chunk");
  }
  *header = msg.header();
  while (reader->Read(&msg)) {
    if (ctx->IsCancelled()) return Cancelled(ctx);
    if (!msg.has_chunk()) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "only chunks may follow the header (got a second header)");
    }
    const std::string& chunk = msg.chunk();
    if (static_cast<std::int64_t>(bytes->size() + chunk.size()) > max_bytes) {
      return GrpcError(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          "clip larger than the server's max_clip_bytes (" + std::to_string(max_bytes) + " bytes)");
    }
    if (bytes->empty()) {
      // The first chunk's buffer becomes the clip's (no copy; a small clip is one chunk).
      bytes->swap(*msg.mutable_chunk());
    } else {
      bytes->append(chunk);
    }
  }
  // Read() also ends when the call is cancelled (client gone, deadline, shutdown past its
  // grace): the bytes so far are a prefix, never to be taken for the whole clip.
  if (ctx->IsCancelled()) return Cancelled(ctx);
  if (bytes->empty()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "no clip bytes after the header");
  }
  return grpc::Status::OK;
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
