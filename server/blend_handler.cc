// Blend: server-side discrete Hermite blending (METHOD 5), or the plain cut it is measured
// against, optionally stored with provenance.
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/auto_cut.h"
#include "engine/blend.h"
#include "engine/bvh_writer.h"
#include "server/blend_cache.h"
#include "server/clip_handle.h"
#include "server/service_support.h"
#include "server/text_validation.h"
#include "storage/content_id.h"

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
    auto ref_a = ResolveClipHandle(repo_, request->clip_a_id(), "clip_a_id");
    if (!ref_a.ok()) return ToGrpcStatus(ref_a.status());
    auto ref_b = ResolveClipHandle(repo_, request->clip_b_id(), "clip_b_id");
    if (!ref_b.ok()) return ToGrpcStatus(ref_b.status());
    BlendOptions options;
    options.cut_a = request->cut_a();
    options.cut_b = request->cut_b();
    options.before = request->before() == 0 ? kDefaultBlendWindow : request->before();
    options.after = request->after() == 0 ? kDefaultBlendWindow : request->after();
    options.align_root = !request->no_align();
    // Decoded clips and their whole-clip peaks come from the cache, the output goes into a
    // reused buffer: on long clips the blend itself is then the only per-call work (#6).
    auto a = blend_cache_.Get(repo_, ref_a->id);
    if (!a.ok()) return ToGrpcStatus(a.status(), "clip_a");
    auto b = blend_cache_.Get(repo_, ref_b->id);
    if (!b.ok()) return ToGrpcStatus(b.status(), "clip_b");
    if (ctx->IsCancelled()) return Cancelled(ctx);
    if (request->auto_cut()) {
      AutoCutOptions ac;
      ac.before = options.before;
      ac.after = options.after;
      if (request->has_cut_a_range()) {
        ac.range_a = {request->cut_a_range().first(), request->cut_a_range().last()};
      }
      if (request->has_cut_b_range()) {
        ac.range_b = {request->cut_b_range().first(), request->cut_b_range().last()};
      }
      if (request->auto_cut_window() != 0) ac.window = request->auto_cut_window();
      ac.up_axis = options.up_axis;
      auto chosen = ChooseCut((*a)->clip, (*b)->clip, ac);
      if (!chosen.ok()) return ToGrpcStatus(chosen.status(), "auto_cut");
      options.cut_a = chosen->cut_a;
      options.cut_b = chosen->cut_b;
      v1::AutoCut* out = response->mutable_auto_cut();
      out->set_cut_a(chosen->cut_a);
      out->set_cut_b(chosen->cut_b);
      out->set_cost(chosen->cost);
      out->set_pairs_compared(chosen->compared);
      if (ctx->IsCancelled()) return Cancelled(ctx);
    } else if (request->has_cut_a_range() || request->has_cut_b_range() ||
               request->auto_cut_window() != 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "cut_a_range, cut_b_range and auto_cut_window need auto_cut");
    }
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
    // With plain_cut the output is the plain cut; the window and quality stay the blend's.
    std::optional<Clip> plain;
    if (request->plain_cut()) {
      auto cut = PlainCut((*a)->clip, (*b)->clip, options);
      if (!cut.ok()) return ToGrpcStatus(cut.status());
      plain = std::move(cut).value();
    }
    const Clip& output = plain ? *plain : blended->clip;
    // The BVH text is written only when someone reads it: writing 10,000 frames costs far more
    // than blending them.
    const bool need_bvh = request->store() || !request->omit_bvh();
    std::string bvh = need_bvh ? WriteBvh(output) : std::string();

    response->set_t1(blended->t1);
    response->set_t0(blended->t0);
    response->set_t2(blended->t2);
    response->set_frames(output.motion.frames);
    response->set_frame_time(output.motion.frame_time);
    ToProto(blended->quality, response->mutable_quality());
    response->set_max_offset_difference(blended->offsets.largest);
    if (blended->offsets.largest > 0) {
      response->set_max_offset_joint(blended->offsets.joint +
                                     (blended->offsets.end_site ? " End Site" : ""));
    }
    // The names of clips given by full id (resolved without a read): one index read each.
    for (auto* ref : {&*ref_a, &*ref_b}) {
      if (!ref->name.empty()) continue;
      auto named = repo_.FindClipsByIdPrefix(ref->id, 1);
      if (named.ok() && !named->empty()) ref->name = named->front().name;
    }
    response->mutable_clip_a()->set_id(ref_a->id);
    response->mutable_clip_a()->set_name(ref_a->name);
    response->mutable_clip_b()->set_id(ref_b->id);
    response->mutable_clip_b()->set_name(ref_b->name);

    if (request->store()) {
      NewClip clip;
      // Store what a download will return: the written BVH, parsed back, so the stored motion
      // equals the stored text to the precision written.
      auto reread = ReadBvh(bvh, ReaderLimits());
      if (!reread.ok()) return ToGrpcStatus(reread.status(), "re-reading the result");
      clip.clip = std::move(reread).value();
      auto sig = motiondb::Analyze(clip.clip, AnalysisOptions{});
      if (!sig.ok()) return ToGrpcStatus(sig.status());
      clip.signature = std::move(sig).value();
      if (!request->store_name().empty()) {
        clip.name = request->store_name();
        if (Status taken = CheckNameFree(repo_, clip.name, ContentId(bvh)); !taken.ok()) {
          return ToGrpcStatus(taken, "store_name");
        }
      } else {
        // A made-up name is made unique: a second blend of the same parents gets " (2)".
        const std::string base =
            std::string(plain ? "cut(" : "blend(") + ref_a->name + "," + ref_b->name + ")";
        auto mine = repo_.FindClipsByName(base, 1);
        const bool same = mine.ok() && !mine->empty() && mine->front().id == ContentId(bvh);
        auto name = same ? Result<std::string>(base) : FreeName(repo_, base);
        if (!name.ok()) return ToGrpcStatus(name.status(), "store_name");
        clip.name = *name;
      }
      if (!request->no_parent_tags()) {
        // A's tags, then B's for the keys A lacks; the request's override both.
        for (const std::string& parent : {ref_a->id, ref_b->id}) {
          auto info = repo_.GetClip(parent);
          if (!info.ok()) return ToGrpcStatus(info.status(), "reading a parent's tags");
          for (const auto& [k, v] : info->info.tags) clip.tags.emplace(k, v);
        }
      }
      for (const auto& [k, v] : request->tags()) clip.tags[k] = v;
      Provenance p;
      p.parent_ids = {ref_a->id, ref_b->id};
      nlohmann::json params{{"operation", plain ? "plain_cut" : "blend"},
                            {"cut_a", options.cut_a},
                            {"cut_b", options.cut_b},
                            {"align_root", options.align_root},
                            {"up_axis", options.up_axis}};
      // The window shapes a blend, not a plain cut (the same plain cut is one clip).
      if (!plain) {
        params["before"] = options.before;
        params["after"] = options.after;
      }
      if (request->auto_cut()) params["auto_cut"] = true;
      p.parameters_json = params.dump();
      clip.provenance = std::move(p);
      clip.source = bvh;
      auto put = repo_.PutClip(clip, CancelCheckOf(ctx));
      if (!put.ok()) return WriteStatus(ctx, put.status(), "storing the blend");
      if (put->created) ranking_.Invalidate();
      response->set_stored_clip_id(put->id);
      response->set_created(put->created);
    }
    const bool too_large =
        static_cast<std::int64_t>(bvh.size()) > limits_.max_message_bytes - kMessageOverheadBytes;
    if (too_large && !request->store()) {
      return GrpcError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                       std::string(plain ? "plain cut (" : "blended clip (") +
                           std::to_string(bvh.size()) +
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
