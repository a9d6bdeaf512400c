#include "client/rpc_blend.h"

#include <cstdio>
#include <fstream>

#include "client/rpc_client.h"

namespace motiondb::cli {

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
  if (!args.store_name.empty()) {
    req.set_store(true);
    req.set_store_name(args.store_name);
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
  const auto& q = resp.quality();
  if (global.json) {
    nlohmann::json j = {{"t1", resp.t1()},
                        {"t0", resp.t0()},
                        {"t2", resp.t2()},
                        {"frames", resp.frames()},
                        {"frame_time", resp.frame_time()},
                        {"quality",
                         {{"blend_peak", Num(q.blend_peak())},
                          {"cut_peak", Num(q.cut_peak())},
                          {"source_a_peak", Num(q.source_a_peak())},
                          {"source_b_peak", Num(q.source_b_peak())}}},
                        {"output", args.output},
                        {"stored_id", resp.stored_clip_id()}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("blended %d frames (window %d..%d, cut at %d)\n", resp.frames(), resp.t1(), resp.t2(),
              resp.t0());
  std::printf("peak angular acceleration (deg/s^2): blend %s, plain cut %s, A %s, B %s\n",
              FormatDouble(q.blend_peak(), 1).c_str(), FormatDouble(q.cut_peak(), 1).c_str(),
              FormatDouble(q.source_a_peak(), 1).c_str(),
              FormatDouble(q.source_b_peak(), 1).c_str());
  if (!args.output.empty()) std::printf("wrote %s\n", args.output.c_str());
  if (!resp.stored_clip_id().empty()) {
    std::printf("stored as %s%s\n", resp.stored_clip_id().c_str(),
                resp.created() ? "" : " (already stored)");
  }
  return 0;
}

}  // namespace motiondb::cli
