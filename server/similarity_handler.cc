// FindSimilar: the request converted for the search library (search/similar_search.h), its
// answer converted back. Which path answers (exact, candidate index, scan) is the library's.
#include <chrono>
#include <optional>

#include "search/similar_search.h"
#include "server/clip_handle.h"
#include "server/service_support.h"

namespace motiondb::server {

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

    // Nearest first unless verdict-first is asked for (docs/ranking.md, "Order of results").
    ResultOrder order = ResultOrder::kDistance;
    switch (request->order()) {
      case v1::SIMILAR_ORDER_UNSPECIFIED:
      case v1::SIMILAR_ORDER_DISTANCE:
        break;
      case v1::SIMILAR_ORDER_VERDICT_FIRST:
        order = ResultOrder::kVerdictFirst;
        break;
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                         "order must be UNSPECIFIED, DISTANCE or VERDICT_FIRST");
    }

    search::SimilarRequest search;
    search.analysis = *options;
    search.settings = settings;
    search.rule = *rule;
    search.order = order;
    search.limit = limit;
    search.filter.tags.insert(request->tags().begin(), request->tags().end());
    search.filter.include_derived = request->include_derived();
    search.mirrored = request->mirrored();
    std::optional<Clip> uploaded;
    switch (request->query_case()) {
      case v1::FindSimilarRequest::kClipId: {
        auto ref = ResolveClipHandle(repo_, request->clip_id(), "clip_id");
        if (!ref.ok()) return ToGrpcStatus(ref.status());
        search.clip_id = ref->id;
        break;
      }
      case v1::FindSimilarRequest::kBvh: {
        auto clip = ReadBvh(request->bvh(), ReaderLimits());
        if (!clip.ok()) return ToGrpcStatus(clip.status());
        uploaded = std::move(clip).value();
        search.clip = &*uploaded;
        break;
      }
      default:
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "set clip_id or bvh");
    }

    // An answer that is ready is sent: a client that has gone meanwhile discards it.
    auto answer = search::FindSimilar(repo_, ranking_, search, ReadCancelCheckOf(ctx));
    if (!answer.ok()) {
      if (ctx->IsCancelled() || ctx->deadline() <= std::chrono::system_clock::now()) {
        return Cancelled(ctx);
      }
      return ToGrpcStatus(answer.status());
    }
    response->set_query(search.clip_id);
    for (const search::SimilarResult& res : answer->results) {
      const Comparison& cmp = res.comparison;
      auto* r = response->add_results();
      ToProto(res.info, r->mutable_clip());
      r->set_similar(cmp.similar);
      r->set_delta_energy(cmp.delta_energy);
      r->set_distance(cmp.distance);
      r->set_mapping(cmp.mapping);
      for (const auto& u : cmp.unmatched_joints) r->add_unmatched_joints(u);
      r->set_mirrored(res.mirrored);
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
