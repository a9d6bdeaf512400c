// motiondb blend: splice clip B onto clip A with the discrete Hermite blend (docs/method.md §5).
//
//   motiondb blend --local A.bvh B.bvh --cut-a F --cut-b F [--before N] [--after N]
//                  [--no-align] [--plain-cut] -o OUT.bvh [--json]
//
// --local reads A and B from files and blends here; without it A and B name stored clips and
// the server blends (the remote path). --plain-cut writes (or stores) the plain cut the blend is
// measured against instead of the blend: A up to --cut-a, then B from --cut-b, B moved by the
// same root alignment (engine/blend.h, PlainCut); the report is the blend's. --json prints {a, b,
// cut_a, cut_b, before, after, align, plain_cut, frames, frame_time, t1, t0, t2, quality:
// {blend_peak, cut_peak, source_a_peak, source_b_peak}, output}; quality figures are peak joint
// angular accelerations in deg/s^2 (engine/blend.h).
// Exit codes: 0 success, 1 the output could not be written, 2 bad input
// ("error: FILE:LINE:COL: message" or "error: message" on stderr).
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "client/commands.h"
#include "client/rpc_blend.h"
#include "engine/auto_cut.h"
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
  bool plain_cut = false;  // --plain-cut: the output is the plain cut, not the blend
  std::string output;      // -o
  std::string store;       // --store NAME (remote only): keep the result on the server
  bool store_given = false;
  bool no_parent_tags = false;
  bool auto_cut = false;
  bool cut_a_given = false, cut_b_given = false;
  std::string cut_a_range_text, cut_b_range_text;  // "F:L"
  CutRangeArg cut_a_range, cut_b_range;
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

// "F:L" into a range; false when malformed.
bool ParseRange(const std::string& text, CutRangeArg* out) {
  if (text.empty()) return true;
  const auto colon = text.find(':');
  if (colon == std::string::npos) return false;
  try {
    std::size_t used = 0;
    out->first = std::stoi(text.substr(0, colon), &used);
    if (used != colon) return false;
    const std::string last = text.substr(colon + 1);
    out->last = std::stoi(last, &used);
    if (used != last.size()) return false;
  } catch (const std::exception&) {
    return false;
  }
  out->set = true;
  return true;
}

int RunLocalBlend(const BlendArgs& args, const GlobalOptions& global) {
  if (args.output.empty()) return Fail("blend --local needs -o OUT.bvh");
  if (args.store_given) return Fail("--store needs the server (drop --local)");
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
  std::optional<AutoCutResult> chosen;
  if (args.auto_cut) {
    AutoCutOptions ac;
    ac.before = args.before;
    ac.after = args.after;
    if (args.cut_a_range.set) ac.range_a = {args.cut_a_range.first, args.cut_a_range.last};
    if (args.cut_b_range.set) ac.range_b = {args.cut_b_range.first, args.cut_b_range.last};
    auto c = ChooseCut(*a, *b, ac);
    if (!c.ok()) return Fail("auto_cut: " + c.status().message());
    chosen = *c;
    options.cut_a = c->cut_a;
    options.cut_b = c->cut_b;
  }
  auto blended = Blend(*a, *b, options);
  if (!blended.ok()) return Fail(blended.status().message());
  const BlendResult& r = *blended;
  std::optional<Clip> plain;
  if (args.plain_cut) {
    auto cut = PlainCut(*a, *b, options);
    if (!cut.ok()) return Fail(cut.status().message());
    plain = std::move(cut).value();
  }

  if (Status st = WriteBvhFile(plain ? *plain : r.clip, args.output); !st.ok()) {
    std::fprintf(stderr, "error: %s\n", st.message().c_str());
    return 1;
  }
  BlendReport report;
  report.a = args.a;
  report.b = args.b;
  report.cut_a = options.cut_a;
  report.cut_b = options.cut_b;
  report.before = options.before;
  report.after = options.after;
  report.align = options.align_root;
  report.plain_cut = args.plain_cut;
  report.frames = r.clip.motion.frames;
  report.frame_time = r.clip.motion.frame_time;
  report.t1 = r.t1;
  report.t0 = r.t0;
  report.t2 = r.t2;
  report.blend_peak = r.quality.blend_peak;
  report.cut_peak = r.quality.cut_peak;
  report.source_a_peak = r.quality.source_a_peak;
  report.source_b_peak = r.quality.source_b_peak;
  report.max_offset_difference = r.offsets.largest;
  if (r.offsets.largest > 0) {
    report.max_offset_joint = r.offsets.joint + (r.offsets.end_site ? " End Site" : "");
  }
  if (chosen) report.auto_cut = BlendReport::AutoCut{chosen->cost, chosen->compared};
  report.output = args.output;
  PrintBlendReport(report, global);
  return 0;
}

// The server-side blend: A and B are stored clip handles (client/rpc_blend.h).
int RunRemote(const BlendArgs& args, const GlobalOptions& global) {
  RemoteBlendArgs remote;
  remote.clip_a = args.a;
  remote.clip_b = args.b;
  remote.cut_a = args.cut_a;
  remote.cut_b = args.cut_b;
  remote.before = args.before;
  remote.after = args.after;
  remote.align = !args.no_align;
  remote.plain_cut = args.plain_cut;
  remote.auto_cut = args.auto_cut;
  remote.cut_a_range = args.cut_a_range;
  remote.cut_b_range = args.cut_b_range;
  remote.output = args.output;
  remote.store = args.store_given;
  remote.store_name = args.store;
  remote.no_parent_tags = args.no_parent_tags;
  return RunRemoteBlend(remote, global);
}

int Run(BlendArgs& args, const GlobalOptions& global) {
  if (!ParseRange(args.cut_a_range_text, &args.cut_a_range)) {
    return Fail("--cut-a-range expects FIRST:LAST (frames), got \"" + args.cut_a_range_text + "\"");
  }
  if (!ParseRange(args.cut_b_range_text, &args.cut_b_range)) {
    return Fail("--cut-b-range expects FIRST:LAST (frames), got \"" + args.cut_b_range_text + "\"");
  }
  if (!args.auto_cut && (!args.cut_a_given || !args.cut_b_given)) {
    return Fail("give --cut-a and --cut-b, or --auto-cut to choose them");
  }
  if (args.auto_cut && (args.cut_a_given || args.cut_b_given)) {
    return Fail(
        "--auto-cut chooses the cut frames: give ranges (--cut-a-range, --cut-b-range) "
        "instead of --cut-a / --cut-b");
  }
  if (!args.auto_cut && (args.cut_a_range.set || args.cut_b_range.set)) {
    return Fail("--cut-a-range and --cut-b-range need --auto-cut");
  }
  return args.local ? RunLocalBlend(args, global) : RunRemote(args, global);
}

}  // namespace

void RegisterBlendCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<BlendArgs>();
  auto* cmd = app.add_subcommand("blend", "Splice clip B onto clip A with a Hermite blend");
  cmd->add_flag("--local", args->local, "A and B are BVH files; blend here, without the server");
  cmd->add_option("a", args->a,
                  "Clip A (played up to --cut-a): a stored clip's id, id prefix (>= 6 hex "
                  "digits) or name; a BVH file with --local")
      ->required();
  cmd->add_option("b", args->b, "Clip B (continues from --cut-b): as A")->required();
  auto* cut_a = cmd->add_option("--cut-a", args->cut_a, "Frame of A where B takes over (t0)");
  auto* cut_b = cmd->add_option("--cut-b", args->cut_b, "Frame of B that plays at t0");
  cmd->add_flag("--auto-cut", args->auto_cut,
                "Choose --cut-a and --cut-b: the frames whose poses and velocities differ least "
                "in the body's own frame (engine/auto_cut.h)");
  cmd->add_option("--cut-a-range", args->cut_a_range_text,
                  "With --auto-cut: FIRST:LAST frames of A the cut may be in");
  cmd->add_option("--cut-b-range", args->cut_b_range_text,
                  "With --auto-cut: FIRST:LAST frames of B the cut may be in");
  cmd->add_option("--before", args->before, "Blend window before t0, frames (>= 1)")
      ->capture_default_str();
  cmd->add_option("--after", args->after, "Blend window after t0, frames (>= 1)")
      ->capture_default_str();
  cmd->add_flag("--no-align", args->no_align,
                "Do not move B's horizontal root translation onto A's at the cut");
  cmd->add_flag("--plain-cut", args->plain_cut,
                "Write (or --store) the plain cut instead of the blend: A up to --cut-a, then B "
                "from --cut-b, not blended, with the same root alignment");
  cmd->add_option("-o,--output", args->output, "Where to write the blended BVH");
  auto* store = cmd->add_option("--store", args->store,
                                "Remote only: store the result on the server as NAME (unique; "
                                "--store '' lets the server name it blend(A,B))");
  cmd->add_flag("--no-parent-tags", args->no_parent_tags,
                "With --store: do not copy A's and B's tags to the stored blend");
  cmd->callback([args, &global, cut_a, cut_b, store] {
    args->cut_a_given = cut_a->count() > 0;
    args->cut_b_given = cut_b->count() > 0;
    args->store_given = store->count() > 0;
    global.exit_code = Run(*args, global);
  });
}

}  // namespace motiondb::cli
