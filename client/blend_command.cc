// motiondb blend: splice clip B onto clip A with the discrete Hermite blend (docs/method.md §5).
//
//   motiondb blend --local A.bvh B.bvh --cut-a F --cut-b F [--before N] [--after N]
//                  [--no-align] -o OUT.bvh [--json]
//
// --local reads A and B from files and blends here; without it A and B name stored clips and
// the server blends (the remote path). --json prints {a, b, cut_a, cut_b, before, after, align,
// frames, frame_time, t1, t0, t2, quality: {blend_peak, cut_peak, source_a_peak, source_b_peak},
// output}; quality figures are peak joint angular accelerations in deg/s^2 (engine/blend.h).
// Exit codes: 0 success, 1 the output could not be written, 2 bad input
// ("error: FILE:LINE:COL: message" or "error: message" on stderr).
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "client/commands.h"
#include "client/rpc_blend.h"
#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"

namespace motiondb::cli {
namespace {

struct BlendArgs {
  bool local = false;
  std::string a;  // --local: BVH paths; otherwise stored clip ids
  std::string b;
  int cut_a = 0;
  int cut_b = 0;
  int before = BlendOptions{}.before;
  int after = BlendOptions{}.after;
  bool no_align = false;
  std::string output;  // -o
  std::string store;   // --store NAME (remote only): keep the result on the server
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

// A parse error is located in its file; a file-system error already names the path.
int FailReading(const std::string& path, const Status& status) {
  if (status.has_location()) return Fail(path + ":" + status.ToString());
  return Fail(status.message());
}

int RunLocalBlend(const BlendArgs& args, const GlobalOptions& global) {
  if (args.output.empty()) return Fail("blend --local needs -o OUT.bvh");
  auto a = ReadBvhFile(args.a);
  if (!a.ok()) return FailReading(args.a, a.status());
  auto b = ReadBvhFile(args.b);
  if (!b.ok()) return FailReading(args.b, b.status());

  BlendOptions options;
  options.cut_a = args.cut_a;
  options.cut_b = args.cut_b;
  options.before = args.before;
  options.after = args.after;
  options.align_root = !args.no_align;
  auto blended = Blend(*a, *b, options);
  if (!blended.ok()) return Fail(blended.status().message());
  const BlendResult& r = *blended;

  if (Status st = WriteBvhFile(r.clip, args.output); !st.ok()) {
    std::fprintf(stderr, "error: %s\n", st.message().c_str());
    return 1;
  }

  const BlendQuality& q = r.quality;
  if (global.json) {
    const nlohmann::json out = {
        {"a", args.a},
        {"b", args.b},
        {"cut_a", args.cut_a},
        {"cut_b", args.cut_b},
        {"before", args.before},
        {"after", args.after},
        {"align", options.align_root},
        {"frames", r.clip.motion.frames},
        {"frame_time", r.clip.motion.frame_time},
        {"t1", r.t1},
        {"t0", r.t0},
        {"t2", r.t2},
        {"quality",
         {{"blend_peak", q.blend_peak},
          {"cut_peak", q.cut_peak},
          {"source_a_peak", q.source_a_peak},
          {"source_b_peak", q.source_b_peak}}},
        {"output", args.output},
    };
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("%s: %d frames at %g s (A frames 0..%d, blend %d..%d, then B from frame %d)\n",
              args.output.c_str(), r.clip.motion.frames, r.clip.motion.frame_time, r.t1 - 1, r.t1,
              r.t2, args.cut_b + args.after + 1);
  if (r.root_joint >= 0) {
    std::printf("root aligned: %s moved by (%g, %g, %g)\n",
                r.clip.skeleton.joints[r.root_joint].name.c_str(), r.root_offset[0],
                r.root_offset[1], r.root_offset[2]);
  } else {
    std::printf("root not aligned\n");
  }
  std::printf("peak angular acceleration, deg/s^2: blend %.1f, plain cut %.1f, A %.1f, B %.1f\n",
              q.blend_peak, q.cut_peak, q.source_a_peak, q.source_b_peak);
  return 0;
}

// The server-side blend: A and B are stored clip ids (client/rpc_blend.h).
int RunRemote(const BlendArgs& args, const GlobalOptions& global) {
  RemoteBlendArgs remote;
  remote.clip_a = args.a;
  remote.clip_b = args.b;
  remote.cut_a = args.cut_a;
  remote.cut_b = args.cut_b;
  remote.before = args.before;
  remote.after = args.after;
  remote.align = !args.no_align;
  remote.output = args.output;
  remote.store_name = args.store;
  return RunRemoteBlend(remote, global);
}

}  // namespace

void RegisterBlendCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<BlendArgs>();
  auto* cmd = app.add_subcommand("blend", "Splice clip B onto clip A with a Hermite blend");
  cmd->add_flag("--local", args->local, "A and B are BVH files; blend here, without the server");
  cmd->add_option("a", args->a, "Clip A (played up to --cut-a): a BVH file with --local")
      ->required();
  cmd->add_option("b", args->b, "Clip B (continues from --cut-b): a BVH file with --local")
      ->required();
  cmd->add_option("--cut-a", args->cut_a, "Frame of A where B takes over (t0)")->required();
  cmd->add_option("--cut-b", args->cut_b, "Frame of B that plays at t0")->required();
  cmd->add_option("--before", args->before, "Blend window before t0, frames (>= 1)")
      ->capture_default_str();
  cmd->add_option("--after", args->after, "Blend window after t0, frames (>= 1)")
      ->capture_default_str();
  cmd->add_flag("--no-align", args->no_align,
                "Do not move B's horizontal root translation onto A's at the cut");
  cmd->add_option("-o,--output", args->output, "Where to write the blended BVH");
  cmd->add_option("--store", args->store, "Remote only: store the result on the server as NAME");
  cmd->callback([args, &global] {
    global.exit_code = args->local ? RunLocalBlend(*args, global) : RunRemote(*args, global);
  });
}

}  // namespace motiondb::cli
