// FindSimilar: the ranked list from the cached RankingIndex, with the paper verdict per result.
#include <optional>

#include "engine/ranking.h"
#include "engine/similarity.h"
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

}  // namespace motiondb::server
