// Blend: server-side discrete Hermite blending (METHOD 5), optionally stored with provenance.
#include <nlohmann/json.hpp>

#include "engine/blend.h"
#include "engine/bvh_writer.h"
#include "server/blend_cache.h"
#include "server/service_support.h"
#include "server/text_validation.h"

namespace motiondb::server {

grpc::Status MotionDbService::Blend(Ctx* ctx, const v1::BlendRequest* request,
                                    v1::BlendResponse* response) {
  // Blend without store only reads; storing the result needs write (auth.h).
  return Call("Blend", ctx, RequiredRoleForBlend(request->store()), [&]() -> grpc::Status {
    if (request->store()) {
      if (!request->store_name().empty()) {
        if (auto bad = ValidateClipName("store_name", request->store_name()); !bad.ok()) return bad;
      }
      if (auto bad = ValidateTagValues(request->tags()); !bad.ok()) return bad;
    }
    BlendOptions options;
    options.cut_a = request->cut_a();
    options.cut_b = request->cut_b();
    options.before = request->before() == 0 ? kDefaultBlendWindow : request->before();
    options.after = request->after() == 0 ? kDefaultBlendWindow : request->after();
    options.align_root = !request->no_align();
    // Decoded clips and their whole-clip peaks come from the cache, the output goes into a
    // reused buffer: on long clips the blend itself is then the only per-call work (#6).
    auto a = blend_cache_.Get(repo_, request->clip_a_id());
    if (!a.ok()) return ToGrpcStatus(a.status(), "clip_a");
    auto b = blend_cache_.Get(repo_, request->clip_b_id());
    if (!b.ok()) return ToGrpcStatus(b.status(), "clip_b");
    if (ctx->IsCancelled()) return Cancelled(ctx);
    options.measure_sources = false;
    BlendBufferLease blended(blend_cache_);
    const Status blend_status = BlendInto((*a)->clip, (*b)->clip, options, *blended);
    if (!blend_status.ok()) {
      // The engine names the window it was given; say when that was the default for a 0.
      std::string note;
      const std::string& m = blend_status.message();
      if (request->before() == 0 && m.find("before") != std::string::npos) {
        note += " (before = 0 asks for the default, " + std::to_string(kDefaultBlendWindow) + ")";
      }
      if (request->after() == 0 && m.find("after") != std::string::npos) {
        note += " (after = 0 asks for the default, " + std::to_string(kDefaultBlendWindow) + ")";
      }
      return ToGrpcStatus(Status(blend_status.code(), m + note));
    }
    blended->quality.source_a_peak = (*a)->peak;
    blended->quality.source_b_peak = (*b)->peak;
    // The BVH text is written only when someone reads it: writing 10,000 frames costs far more
    // than blending them.
    const bool need_bvh = request->store() || !request->omit_bvh();
    std::string bvh = need_bvh ? WriteBvh(blended->clip) : std::string();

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

}  // namespace motiondb::server
