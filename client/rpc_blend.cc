#include "client/rpc_blend.h"

#include <cstdio>
#include <fstream>

#include "client/rpc_client.h"

namespace motiondb::cli {

void PrintBlendReport(const BlendReport& r, const GlobalOptions& global) {
  if (global.json) {
    nlohmann::json auto_cut = nullptr;
    if (r.auto_cut) {
      auto_cut = {{"cut_a", r.cut_a},
                  {"cut_b", r.cut_b},
                  {"cost", Num(r.auto_cut->cost)},
                  {"pairs_compared", r.auto_cut->pairs_compared}};
    }
    const nlohmann::json j = {{"a", r.a},
                              {"b", r.b},
                              {"a_id", r.a_id},
                              {"b_id", r.b_id},
                              {"cut_a", r.cut_a},
                              {"cut_b", r.cut_b},
                              {"before", r.before},
                              {"after", r.after},
                              {"align", r.align},
                              {"plain_cut", r.plain_cut},
                              {"frames", r.frames},
                              {"frame_time", r.frame_time},
                              {"t1", r.t1},
                              {"t0", r.t0},
                              {"t2", r.t2},
                              {"quality",
                               {{"blend_peak", Num(r.blend_peak)},
                                {"cut_peak", Num(r.cut_peak)},
                                {"source_a_peak", Num(r.source_a_peak)},
                                {"source_b_peak", Num(r.source_b_peak)}}},
                              {"max_offset_difference", Num(r.max_offset_difference)},
                              {"max_offset_joint", r.max_offset_joint},
                              {"auto_cut", auto_cut},
                              {"output", r.output},
                              {"stored_id", r.stored_id}};
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("A: %s\nB: %s\n", r.a.c_str(), r.b.c_str());
  std::printf("cut: A frame %d -> B frame %d%s, window %d before + %d after, root %s\n", r.cut_a,
              r.cut_b, r.auto_cut ? " (chosen automatically)" : "", r.before, r.after,
              r.align ? "aligned" : "not aligned");
  if (r.auto_cut) {
    std::printf(
        "auto-cut cost: %s (pose and velocity difference in the body's frame, file "
        "units; %lld frame pairs compared)\n",
        FormatDouble(r.auto_cut->cost, 3).c_str(), r.auto_cut->pairs_compared);
  }
  if (r.plain_cut) {
    std::printf(
        "output: the plain cut, %d frames at %s s per frame (A frames 0..%d, then B from frame "
        "%d, not blended)\n",
        r.frames, FormatDouble(r.frame_time, 6).c_str(), r.t0 - 1, r.cut_b);
  } else {
    std::printf(
        "output: %d frames at %s s per frame (A frames 0..%d, blend %d..%d, then B from "
        "frame %d)\n",
        r.frames, FormatDouble(r.frame_time, 6).c_str(), r.t1 - 1, r.t1, r.t2,
        r.cut_b + r.after + 1);
  }
  std::printf("peak angular acceleration, deg/s^2: blend %s, plain cut %s, A %s, B %s\n",
              FormatDouble(r.blend_peak, 1).c_str(), FormatDouble(r.cut_peak, 1).c_str(),
              FormatDouble(r.source_a_peak, 1).c_str(), FormatDouble(r.source_b_peak, 1).c_str());
  if (r.max_offset_difference > 0) {
    std::printf("bone lengths differ: up to %s units (%s); A's skeleton is used\n",
                FormatDouble(r.max_offset_difference, 3).c_str(), r.max_offset_joint.c_str());
  } else {
    std::printf("bone lengths: the same\n");
  }
  if (!r.output.empty()) std::printf("wrote %s\n", r.output.c_str());
  if (!r.stored_id.empty()) {
    std::printf("stored as %s%s\n", ClipLabel(r.stored_id, r.stored_name).c_str(),
                r.created ? "" : " (already stored)");
  }
}

int RunRemoteBlend(const RemoteBlendArgs& args, const GlobalOptions& global) {
  if (args.before < 1 || args.after < 1) return ReportUsageError("--before/--after must be >= 1");
  auto stub = MakeStub(global);
  v1::BlendRequest req;
  req.set_clip_a_id(args.clip_a);
  req.set_clip_b_id(args.clip_b);
  req.set_cut_a(args.cut_a);
  req.set_cut_b(args.cut_b);
  req.set_before(args.before);
  req.set_after(args.after);
  req.set_no_align(!args.align);
  req.set_plain_cut(args.plain_cut);
  req.set_auto_cut(args.auto_cut);
  if (args.cut_a_range.set) {
    req.mutable_cut_a_range()->set_first(args.cut_a_range.first);
    req.mutable_cut_a_range()->set_last(args.cut_a_range.last);
  }
  if (args.cut_b_range.set) {
    req.mutable_cut_b_range()->set_first(args.cut_b_range.first);
    req.mutable_cut_b_range()->set_last(args.cut_b_range.last);
  }
  if (args.store) {
    req.set_store(true);
    req.set_store_name(args.store_name);
    req.set_no_parent_tags(args.no_parent_tags);
  }
  req.set_omit_bvh(args.output.empty());
  v1::BlendResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->Blend(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  std::string bvh = resp.bvh();
  if (!args.output.empty()) {
    if (resp.bvh_omitted()) {
      // Too large for one message: the server stored it; fetch it by streaming.
      bvh.clear();
      st = DownloadClip(*stub, resp.stored_clip_id(), &bvh, nullptr);
      if (!st.ok()) return ReportRpcError(st, global);
    }
    std::ofstream out(args.output, std::ios::binary | std::ios::trunc);
    out.write(bvh.data(), static_cast<std::streamsize>(bvh.size()));
    if (!out) {
      std::fprintf(stderr, "error: cannot write %s\n", args.output.c_str());
      return 1;
    }
  }
  BlendReport r;
  r.a = ClipLabel(resp.clip_a().id(), resp.clip_a().name());
  r.b = ClipLabel(resp.clip_b().id(), resp.clip_b().name());
  r.a_id = resp.clip_a().id();
  r.b_id = resp.clip_b().id();
  r.cut_a = resp.has_auto_cut() ? resp.auto_cut().cut_a() : args.cut_a;
  r.cut_b = resp.has_auto_cut() ? resp.auto_cut().cut_b() : args.cut_b;
  r.before = args.before;
  r.after = args.after;
  r.align = args.align;
  r.plain_cut = args.plain_cut;
  r.frames = resp.frames();
  r.frame_time = resp.frame_time();
  r.t1 = resp.t1();
  r.t0 = resp.t0();
  r.t2 = resp.t2();
  r.blend_peak = resp.quality().blend_peak();
  r.cut_peak = resp.quality().cut_peak();
  r.source_a_peak = resp.quality().source_a_peak();
  r.source_b_peak = resp.quality().source_b_peak();
  r.max_offset_difference = resp.max_offset_difference();
  r.max_offset_joint = resp.max_offset_joint();
  if (resp.has_auto_cut()) {
    r.auto_cut = BlendReport::AutoCut{resp.auto_cut().cost(), resp.auto_cut().pairs_compared()};
  }
  r.output = args.output;
  r.stored_id = resp.stored_clip_id();
  r.created = resp.created();
  if (!r.stored_id.empty() && !global.json) {
    v1::GetClipRequest get;
    get.set_id(r.stored_id);
    v1::GetClipResponse info;
    auto c2 = MakeContext();
    if (stub->GetClip(c2.get(), get, &info).ok()) r.stored_name = info.clip().name();
  }
  PrintBlendReport(r, global);
  return 0;
}

}  // namespace motiondb::cli
