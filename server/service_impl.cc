#include "server/service_impl.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>

#include "engine/blend.h"
#include "engine/bvh_writer.h"
#include "engine/ranking.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "server/proto_convert.h"
#include "server/status_mapping.h"

namespace motiondb::server {
namespace {

constexpr std::int64_t kDefaultChunkBytes = 1 << 20;
constexpr int kDefaultSimilarLimit = 10;
constexpr int kMaxSimilarLimit = 1000;
constexpr int kDefaultBlendWindow = 10;
// Room left in a message for everything but the payload (field tags, ClipInfo, ...).
constexpr std::int64_t kMessageOverheadBytes = 64 << 10;

grpc::Status Cancelled(grpc::ServerContext* ctx) {
  if (ctx->deadline() <= std::chrono::system_clock::now()) {
    return GrpcError(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded");
  }
  return GrpcError(grpc::StatusCode::CANCELLED, "cancelled by the client");
}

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
    bytes->append(chunk);
  }
  if (bytes->empty()) {
    return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "no clip bytes after the header");
  }
  return grpc::Status::OK;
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

}  // namespace

MotionDbService::MotionDbService(Repository& repo, Log& log, ServiceLimits limits)
    : repo_(repo), log_(log), limits_(limits), started_(std::chrono::steady_clock::now()) {}

BvhLimits MotionDbService::ReaderLimits() const {
  BvhLimits l;
  l.max_bytes = static_cast<std::size_t>(limits_.max_clip_bytes);
  l.max_frames = limits_.max_frames;
  return l;
}

template <typename Body>
grpc::Status MotionDbService::Call(const char* method, Ctx* ctx, Body&& body) {
  const auto start = std::chrono::steady_clock::now();
  const std::string id = RequestId(ctx, next_request_id_.fetch_add(1));
  ctx->AddInitialMetadata("x-request-id", id);
  grpc::Status status;
  try {
    status = body();
  } catch (const std::exception& e) {
    // The engine and storage return errors as values; this catches what escapes from the
    // standard library (bad_alloc) so one bad request cannot take the daemon down.
    status = GrpcError(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    status = GrpcError(grpc::StatusCode::INTERNAL, "internal error");
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  LogFields fields = {{"id", id},
                      {"method", method},
                      {"code", GrpcCodeName(status.error_code())},
                      {"latency_ms", std::round(ms * 1000.0) / 1000.0},
                      {"peer", ctx->peer()}};
  if (!status.ok()) fields.emplace_back("error", status.error_message());
  const bool server_fault = status.error_code() == grpc::StatusCode::INTERNAL ||
                            status.error_code() == grpc::StatusCode::UNKNOWN ||
                            status.error_code() == grpc::StatusCode::DATA_LOSS;
  log_.Event(server_fault ? spdlog::level::err : spdlog::level::info, "call", fields);
  return status;
}

grpc::Status MotionDbService::UploadClip(Ctx* ctx,
                                         grpc::ServerReader<v1::UploadClipRequest>* reader,
                                         v1::UploadClipResponse* response) {
  return Call("UploadClip", ctx, [&]() -> grpc::Status {
    v1::UploadHeader header;
    NewClip clip;
    grpc::Status read = ReadClipStream(ctx, reader, limits_.max_clip_bytes, &header, &clip.source);
    if (!read.ok()) return read;
    auto options = FromProto(header.settings());
    if (!options.ok()) return ToGrpcStatus(options.status());
    auto parsed = ReadBvh(clip.source, ReaderLimits());
    if (!parsed.ok()) return ToGrpcStatus(parsed.status());
    clip.clip = std::move(parsed).value();
    // The stored signature always uses the default settings (the one similarity search
    // compares by default); other settings are stored beside it.
    auto signature = motiondb::Analyze(clip.clip, AnalysisOptions{});
    if (!signature.ok()) return ToGrpcStatus(signature.status());
    clip.signature = std::move(signature).value();
    clip.name = header.name();
    for (const auto& [k, v] : header.tags()) clip.tags[k] = v;
    if (!IsDefault(*options)) {
      // Stored in the same transaction as the clip, so the upload stays all or nothing.
      auto extra = motiondb::Analyze(clip.clip, *options);
      if (!extra.ok()) return ToGrpcStatus(extra.status());
      clip.extra_signatures.push_back(std::move(extra).value());
    }
    auto put = repo_.PutClip(clip);
    if (!put.ok()) return ToGrpcStatus(put.status());
    if (put->created) ranking_.Invalidate();
    auto stored = repo_.GetClip(put->id);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    response->set_id(put->id);
    response->set_created(put->created);
    ToProto(stored->info, response->mutable_clip());
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::GetClip(Ctx* ctx, const v1::GetClipRequest* request,
                                      v1::GetClipResponse* response) {
  return Call("GetClip", ctx, [&]() -> grpc::Status {
    auto stored = repo_.GetClip(request->id());
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    ToProto(stored->info, response->mutable_clip());
    if (request->include_signature()) ToProto(stored->signature, response->mutable_signature());
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::ListClips(Ctx* ctx, const v1::ListClipsRequest* request,
                                        v1::ListClipsResponse* response) {
  return Call("ListClips", ctx, [&]() -> grpc::Status {
    motiondb::ListClipsRequest req;
    req.page_size = request->page_size();
    req.page_token = request->page_token();
    req.filter.name_prefix = request->name_prefix();
    for (const auto& [k, v] : request->tags()) req.filter.tags[k] = v;
    auto page = repo_.ListClips(req);
    if (!page.ok()) return ToGrpcStatus(page.status());
    for (const auto& info : page->clips) ToProto(info, response->add_clips());
    response->set_next_page_token(page->next_page_token);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::DeleteClip(Ctx* ctx, const v1::DeleteClipRequest* request,
                                         v1::DeleteClipResponse*) {
  return Call("DeleteClip", ctx, [&]() -> grpc::Status {
    Status deleted = repo_.DeleteClip(request->id());
    if (deleted.ok()) ranking_.Invalidate();
    return ToGrpcStatus(deleted);
  });
}

grpc::Status MotionDbService::DownloadClip(Ctx* ctx, const v1::DownloadClipRequest* request,
                                           grpc::ServerWriter<v1::DownloadClipResponse>* writer) {
  return Call("DownloadClip", ctx, [&]() -> grpc::Status {
    if (request->chunk_bytes() < 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "chunk_bytes must be >= 0");
    }
    auto stored = repo_.GetClip(request->id());
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    std::int64_t chunk = request->chunk_bytes() > 0 ? request->chunk_bytes() : kDefaultChunkBytes;
    chunk = std::min(chunk, limits_.max_message_bytes - kMessageOverheadBytes);
    chunk = std::max<std::int64_t>(chunk, 1);
    const std::int64_t size = stored->info.byte_size;
    std::int64_t offset = 0;
    bool first = true;
    while (first || offset < size) {
      if (ctx->IsCancelled()) return Cancelled(ctx);
      auto part = repo_.ReadClipSource(request->id(), offset, chunk);
      if (!part.ok()) return ToGrpcStatus(part.status());
      if (part->empty() && offset < size) {
        return GrpcError(grpc::StatusCode::INTERNAL, "stored source shorter than its size");
      }
      v1::DownloadClipResponse msg;
      if (first) ToProto(stored->info, msg.mutable_clip());
      offset += static_cast<std::int64_t>(part->size());
      msg.set_chunk(std::move(part).value());
      if (!writer->Write(msg)) return Cancelled(ctx);
      first = false;
    }
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::Analyze(Ctx* ctx, grpc::ServerReader<v1::AnalyzeRequest>* reader,
                                      v1::AnalyzeResponse* response) {
  return Call("Analyze", ctx, [&]() -> grpc::Status {
    v1::AnalyzeHeader header;
    std::string bytes;
    grpc::Status read = ReadClipStream(ctx, reader, limits_.max_clip_bytes, &header, &bytes);
    if (!read.ok()) return read;
    auto options = FromProto(header.settings());
    if (!options.ok()) return ToGrpcStatus(options.status());
    auto clip = ReadBvh(bytes, ReaderLimits());
    if (!clip.ok()) return ToGrpcStatus(clip.status());
    auto signature = motiondb::Analyze(*clip, *options);
    if (!signature.ok()) return ToGrpcStatus(signature.status());
    ToProto(*signature, response->mutable_signature());
    response->set_joints(static_cast<int>(clip->skeleton.joints.size()));
    response->set_channels(clip->skeleton.channel_count);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::RecommendEdits(Ctx* ctx, const v1::RecommendEditsRequest* request,
                                             v1::RecommendEditsResponse* response) {
  return Call("RecommendEdits", ctx, [&]() -> grpc::Status {
    auto stored = repo_.GetClip(request->id());
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    const Signature& sig = stored->signature;
    ToProto(stored->info, response->mutable_clip());
    const auto& g = sig.grouping;
    for (std::size_t j = 0; j < sig.joint_names.size() && j < g.cluster_of_joint.size(); ++j) {
      if (g.cluster_of_joint[j] == 0) {
        response->add_major_joints(sig.joint_names[j]);
      } else {
        auto* m = response->add_minor_joints();
        m->set_name(sig.joint_names[j]);
        m->set_cluster(g.cluster_of_joint[j]);
        m->set_energy(j < sig.joints.size() ? sig.joints[j].energy : 0.0);
        if (j < g.limits.size()) ToProto(g.limits[j], m->mutable_limit());
      }
    }
    response->set_recommendation(RecommendationText(sig));
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::FindSimilar(Ctx* ctx, const v1::FindSimilarRequest* request,
                                          v1::FindSimilarResponse* response) {
  return Call("FindSimilar", ctx, [&]() -> grpc::Status {
    const int limit = request->limit() == 0 ? kDefaultSimilarLimit : request->limit();
    if (limit < 1 || limit > kMaxSimilarLimit) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "limit must be 1.." + std::to_string(kMaxSimilarLimit));
    }
    auto rule = FromProto(request->rule());
    if (!rule.ok()) return ToGrpcStatus(rule.status());
    auto options = FromProto(request->settings());
    if (!options.ok()) return ToGrpcStatus(options.status());
    const SignatureSettings settings = SettingsOf(*options);

    std::optional<Signature> query;
    std::string query_id;
    switch (request->query_case()) {
      case v1::FindSimilarRequest::kClipId: {
        query_id = request->clip_id();
        auto sig = repo_.GetSignature(query_id, settings);
        if (!sig.ok() && sig.status().code() == StatusCode::kNotFound) {
          // The clip may be stored without a signature for these settings: compute it.
          auto clip = repo_.GetClipData(query_id);
          if (!clip.ok()) return ToGrpcStatus(clip.status());
          auto computed = motiondb::Analyze(*clip, *options);
          if (!computed.ok()) return ToGrpcStatus(computed.status());
          query = std::move(computed).value();
        } else if (!sig.ok()) {
          return ToGrpcStatus(sig.status());
        } else {
          query = std::move(sig).value();
        }
        break;
      }
      case v1::FindSimilarRequest::kBvh: {
        auto clip = ReadBvh(request->bvh(), ReaderLimits());
        if (!clip.ok()) return ToGrpcStatus(clip.status());
        auto computed = motiondb::Analyze(*clip, *options);
        if (!computed.ok()) return ToGrpcStatus(computed.status());
        query = std::move(computed).value();
        break;
      }
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "set clip_id or bvh");
    }

    ResultOrder order = ResultOrder::kVerdictFirst;
    switch (request->order()) {
      case v1::SIMILAR_ORDER_VERDICT_FIRST:
        break;
      case v1::SIMILAR_ORDER_DISTANCE:
        order = ResultOrder::kDistance;
        break;
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                         "order must be VERDICT_FIRST or DISTANCE");
    }

    auto library = ranking_.Get(repo_, settings, [ctx] { return ctx->IsCancelled(); });
    if (ctx->IsCancelled()) return Cancelled(ctx);
    if (!library.ok()) return ToGrpcStatus(library.status());
    const RankedLibrary& lib = **library;
    std::optional<std::size_t> self;  // the query itself is not a result
    if (!query_id.empty()) {
      auto it = std::lower_bound(lib.ids.begin(), lib.ids.end(), query_id);
      if (it != lib.ids.end() && *it == query_id) {
        self = static_cast<std::size_t>(it - lib.ids.begin());
      } else {
        // ForEachSignature promises id order; fall back to a scan should that ever change.
        it = std::find(lib.ids.begin(), lib.ids.end(), query_id);
        if (it != lib.ids.end()) self = static_cast<std::size_t>(it - lib.ids.begin());
      }
    }
    // Ties in distance keep the index order, which is clip id order: answers are stable.
    std::vector<SimilarMatch> hits =
        RankSimilar(*query, lib.signatures, lib.index, self, *rule, order);
    if (hits.size() > static_cast<std::size_t>(limit)) hits.resize(limit);
    response->set_query(query_id);
    for (const SimilarMatch& h : hits) {
      const std::string& id = lib.ids[h.index];
      auto info = repo_.GetClip(id);
      if (!info.ok()) {
        if (info.status().code() == StatusCode::kNotFound) continue;  // deleted meanwhile
        return ToGrpcStatus(info.status());
      }
      const Comparison& cmp = h.comparison;
      auto* r = response->add_results();
      ToProto(info->info, r->mutable_clip());
      r->set_similar(cmp.similar);
      r->set_delta_energy(cmp.delta_energy);
      r->set_distance(cmp.distance);
      r->set_mapping(cmp.mapping);
      for (const auto& u : cmp.unmatched_joints) r->add_unmatched_joints(u);
    }
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::Blend(Ctx* ctx, const v1::BlendRequest* request,
                                    v1::BlendResponse* response) {
  return Call("Blend", ctx, [&]() -> grpc::Status {
    BlendOptions options;
    options.cut_a = request->cut_a();
    options.cut_b = request->cut_b();
    options.before = request->before() == 0 ? kDefaultBlendWindow : request->before();
    options.after = request->after() == 0 ? kDefaultBlendWindow : request->after();
    options.align_root = !request->no_align();
    auto a = repo_.GetClipData(request->clip_a_id());
    if (!a.ok()) return ToGrpcStatus(a.status(), "clip_a");
    auto b = repo_.GetClipData(request->clip_b_id());
    if (!b.ok()) return ToGrpcStatus(b.status(), "clip_b");
    if (ctx->IsCancelled()) return Cancelled(ctx);
    auto blended = motiondb::Blend(*a, *b, options);
    if (!blended.ok()) return ToGrpcStatus(blended.status());
    std::string bvh = WriteBvh(blended->clip);

    response->set_t1(blended->t1);
    response->set_t0(blended->t0);
    response->set_t2(blended->t2);
    response->set_frames(blended->clip.motion.frames);
    response->set_frame_time(blended->clip.motion.frame_time);
    ToProto(blended->quality, response->mutable_quality());

    if (request->store()) {
      NewClip clip;
      // Store what a download will return: the written BVH, parsed back, so the stored motion
      // equals the stored text to the precision written.
      auto reread = ReadBvh(bvh, ReaderLimits());
      if (!reread.ok()) return ToGrpcStatus(reread.status(), "re-reading the blended clip");
      clip.clip = std::move(reread).value();
      auto sig = motiondb::Analyze(clip.clip, AnalysisOptions{});
      if (!sig.ok()) return ToGrpcStatus(sig.status());
      clip.signature = std::move(sig).value();
      if (!request->store_name().empty()) {
        clip.name = request->store_name();
      } else {
        auto ia = repo_.GetClip(request->clip_a_id());
        auto ib = repo_.GetClip(request->clip_b_id());
        clip.name = "blend(" + (ia.ok() ? ia->info.name : request->clip_a_id()) + "," +
                    (ib.ok() ? ib->info.name : request->clip_b_id()) + ")";
      }
      for (const auto& [k, v] : request->tags()) clip.tags[k] = v;
      Provenance p;
      p.parent_ids = {request->clip_a_id(), request->clip_b_id()};
      p.parameters_json =
          nlohmann::json{{"operation", "blend"},      {"cut_a", options.cut_a},
                         {"cut_b", options.cut_b},    {"before", options.before},
                         {"after", options.after},    {"align_root", options.align_root},
                         {"up_axis", options.up_axis}}
              .dump();
      clip.provenance = std::move(p);
      clip.source = bvh;
      auto put = repo_.PutClip(clip);
      if (!put.ok()) return ToGrpcStatus(put.status(), "storing the blend");
      if (put->created) ranking_.Invalidate();
      response->set_stored_clip_id(put->id);
      response->set_created(put->created);
    }
    const bool too_large =
        static_cast<std::int64_t>(bvh.size()) > limits_.max_message_bytes - kMessageOverheadBytes;
    if (too_large && !request->store()) {
      return GrpcError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                       "blended clip (" + std::to_string(bvh.size()) +
                           " bytes) exceeds the message cap; ask for store and DownloadClip it");
    }
    if (request->omit_bvh() || too_large) {
      response->set_bvh_omitted(true);
    } else {
      response->set_bvh(std::move(bvh));
    }
    return grpc::Status::OK;
  });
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
