// motiondb plot: pictures of a clip, drawn with cairo into PNG files.
//
//   motiondb plot energy   ID|FILE -o energy.png [--energy MODE] [--normalize N] [--clusters
//   K|auto]
//                          [--limits FILE]
//   motiondb plot blend    A B --cut-a F --cut-b F [--before N] [--after N] [--no-align]
//                          [--joint NAME] [--channel Xrotation|...] [--margin FRAMES] -o blend.png
//   motiondb plot skeleton ID|FILE --frame F [--up y|z] [--labels] -o pose.png
//   every plot: [--width PX] [--height PX] [--title TEXT] [--json]
//
// A FILE (an existing path) is read here; anything else is a stored clip id, downloaded from
// the server (--server, $MOTIONDB_SERVER) and computed here by the same engine. What each plot
// shows: client/plot/plot_energy.h, plot_blend.h, plot_skeleton.h.
// --json prints {plot, output, width, height, ...}: energy adds k and clusters [{index, color,
// joints}]; blend adds joint, channel, t1, t0, t2, first_frame, last_frame, quality; skeleton
// adds frame, scale (pixels per unit) and joints [{name, front: [x, y], side: [x, y]}] (pixel
// centres of the dots).
// Exit codes: 0 written, 1 server error or the PNG could not be written, 2 bad input
// ("error: FILE:LINE:COL: message", "error: --frame ...", "error: CODE: message").
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "client/analysis_flags.h"
#include "client/commands.h"
#include "client/plot/plot_blend.h"
#include "client/plot/plot_energy.h"
#include "client/plot/plot_skeleton.h"
#include "client/rpc_client.h"
#include "engine/bvh_reader.h"
#include "engine/signature.h"

namespace motiondb::cli {
namespace {

struct CommonArgs {
  std::string output;
  int width = 0;  // 0: the plot's default
  int height = 0;
  std::string title;
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 2;
}

// Reads src as a BVH file when it exists, else downloads the stored clip it names (a handle:
// id, id prefix or name).
// Returns 0 and fills *clip and *name, or the exit code after printing the error.
int LoadClip(const std::string& src, const GlobalOptions& global, Clip* clip, std::string* name) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(src, ec)) {
    auto read = ReadBvhFile(src);
    if (!read.ok()) {
      if (read.status().has_location()) return Fail(src + ":" + read.status().ToString());
      return Fail(read.status().message());
    }
    *clip = std::move(read).value();
    *name = std::filesystem::path(src).filename().string();
    return 0;
  }
  // Not a file: a stored clip's handle. A path-looking argument is a missing file.
  if (src.empty() || src.find('/') != std::string::npos) {
    return Fail(src + ": " + std::strerror(ENOENT) + " (and not a stored clip's id or name)");
  }
  auto stub = MakeStub(global);
  std::string bytes;
  v1::ClipInfo info;
  grpc::Status st = DownloadClip(*stub, src, &bytes, &info);
  if (!st.ok() && st.error_code() == grpc::StatusCode::NOT_FOUND) {
    return Fail(src + ": no such file, and NOT_FOUND: " + st.error_message());
  }
  if (!st.ok()) return ReportRpcError(st, global);
  auto read = ReadBvh(bytes);
  if (!read.ok()) return Fail("clip " + src + ": " + read.status().ToString());
  *clip = std::move(read).value();
  *name = info.name().empty() ? src : info.name();
  return 0;
}

std::string Hex(const Rgb& c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(std::lround(c.r * 255)),
                static_cast<int>(std::lround(c.g * 255)), static_cast<int>(std::lround(c.b * 255)));
  return buf;
}

void AddCommon(CLI::App* cmd, CommonArgs& c) {
  cmd->add_option("-o,--output", c.output, "Where to write the PNG")->required();
  cmd->add_option("--width", c.width, "Image width, pixels (>= 400)");
  cmd->add_option("--height", c.height, "Image height, pixels (>= 300)");
  cmd->add_option("--title", c.title, "Title (default: the file or clip name)");
}

// --- energy -------------------------------------------------------------------------------

struct EnergyArgs {
  CommonArgs common;
  std::string source;
  AnalysisFlags analysis;
};

int RunEnergy(const EnergyArgs& args, const GlobalOptions& global) {
  auto options = args.analysis.ToOptions();
  if (!options.ok()) return Fail(options.status().message());
  Clip clip;
  std::string name;
  if (int rc = LoadClip(args.source, global, &clip, &name); rc != 0) return rc;
  auto sig = Analyze(clip, *options);
  if (!sig.ok()) return Fail(name + ": " + sig.status().ToString());

  EnergyPlotOptions plot;
  if (args.common.width > 0) plot.width = args.common.width;
  if (args.common.height > 0) plot.height = args.common.height;
  plot.title = args.common.title.empty() ? name + ": joint energies" : args.common.title;
  if (Status st = PlotEnergy(*sig, plot, args.common.output); !st.ok()) {
    std::fprintf(stderr, "error: %s\n", st.message().c_str());
    return st.code() == StatusCode::kInvalidArgument ? 2 : 1;
  }
  if (global.json) {
    nlohmann::json clusters = nlohmann::json::array();
    for (std::size_t c = 0; c < sig->grouping.clusters.size(); ++c) {
      nlohmann::json joints = nlohmann::json::array();
      for (int j : sig->grouping.clusters[c].joints) joints.push_back(sig->joint_names[j]);
      clusters.push_back(
          {{"index", c}, {"color", Hex(kPalette[c % kPalette.size()])}, {"joints", joints}});
    }
    std::printf("%s\n", nlohmann::json{{"plot", "energy"},
                                       {"output", args.common.output},
                                       {"width", plot.width},
                                       {"height", plot.height},
                                       {"k", sig->grouping.clusters.size()},
                                       {"clusters", clusters}}
                            .dump()
                            .c_str());
  } else {
    std::printf("wrote %s (%d x %d)\n", args.common.output.c_str(), plot.width, plot.height);
  }
  return 0;
}

// --- blend --------------------------------------------------------------------------------

struct BlendPlotArgs {
  CommonArgs common;
  std::string a, b;
  int cut_a = 0, cut_b = 0;
  int before = BlendOptions{}.before;
  int after = BlendOptions{}.after;
  bool no_align = false;
  std::string joint, channel;
  int margin = -1;
};

int RunBlendPlot(const BlendPlotArgs& args, const GlobalOptions& global) {
  Clip a, b;
  std::string name_a, name_b;
  if (int rc = LoadClip(args.a, global, &a, &name_a); rc != 0) return rc;
  if (int rc = LoadClip(args.b, global, &b, &name_b); rc != 0) return rc;
  BlendOptions blend;
  blend.cut_a = args.cut_a;
  blend.cut_b = args.cut_b;
  blend.before = args.before;
  blend.after = args.after;
  blend.align_root = !args.no_align;
  BlendPlotOptions plot;
  if (args.common.width > 0) plot.width = args.common.width;
  if (args.common.height > 0) plot.height = args.common.height;
  plot.title = args.common.title.empty() ? name_a + " -> " + name_b : args.common.title;
  plot.joint = args.joint;
  plot.channel = args.channel;
  plot.margin = args.margin;
  auto info = PlotBlend(a, b, blend, plot, args.common.output);
  if (!info.ok()) {
    const bool bad = info.status().code() == StatusCode::kInvalidArgument ||
                     info.status().code() == StatusCode::kFailedPrecondition;
    std::fprintf(stderr, "error: %s\n", info.status().message().c_str());
    return bad ? 2 : 1;
  }
  if (global.json) {
    const BlendQuality& q = info->result.quality;
    std::printf("%s\n", nlohmann::json{{"plot", "blend"},
                                       {"output", args.common.output},
                                       {"width", plot.width},
                                       {"height", plot.height},
                                       {"joint", info->joint},
                                       {"channel", info->channel},
                                       {"t1", info->result.t1},
                                       {"t0", info->result.t0},
                                       {"t2", info->result.t2},
                                       {"first_frame", info->first_frame},
                                       {"last_frame", info->last_frame},
                                       {"quality",
                                        {{"blend_peak", q.blend_peak}, {"cut_peak", q.cut_peak}}}}
                            .dump()
                            .c_str());
  } else {
    std::printf("wrote %s (%d x %d): %s %s, frames %d..%d\n", args.common.output.c_str(),
                plot.width, plot.height, info->joint.c_str(), info->channel.c_str(),
                info->first_frame, info->last_frame);
  }
  return 0;
}

// --- skeleton -----------------------------------------------------------------------------

struct SkeletonArgs {
  CommonArgs common;
  std::string source;
  int frame = 0;
  std::string up = "y";
  bool labels = false;
};

int RunSkeleton(const SkeletonArgs& args, const GlobalOptions& global) {
  SkeletonPlotOptions plot;
  if (args.up == "y" || args.up == "Y") {
    plot.up_axis = 1;
  } else if (args.up == "z" || args.up == "Z") {
    plot.up_axis = 2;
  } else {
    return Fail("--up: expected y or z, found '" + args.up + "'");
  }
  Clip clip;
  std::string name;
  if (int rc = LoadClip(args.source, global, &clip, &name); rc != 0) return rc;
  if (args.common.width > 0) plot.width = args.common.width;
  if (args.common.height > 0) plot.height = args.common.height;
  plot.title = args.common.title.empty() ? name : args.common.title;
  plot.frame = args.frame;
  plot.labels = args.labels;
  auto info = PlotSkeleton(clip, plot, args.common.output);
  if (!info.ok()) {
    std::fprintf(stderr, "error: %s\n", info.status().message().c_str());
    return info.status().code() == StatusCode::kInvalidArgument ? 2 : 1;
  }
  if (global.json) {
    nlohmann::json joints = nlohmann::json::array();
    for (std::size_t j = 0; j < clip.skeleton.joints.size(); ++j) {
      joints.push_back({{"name", clip.skeleton.joints[j].name},
                        {"front", {info->front[j][0], info->front[j][1]}},
                        {"side", {info->side[j][0], info->side[j][1]}}});
    }
    std::printf("%s\n", nlohmann::json{{"plot", "skeleton"},
                                       {"output", args.common.output},
                                       {"width", plot.width},
                                       {"height", plot.height},
                                       {"frame", plot.frame},
                                       {"scale", info->scale},
                                       {"joints", joints}}
                            .dump()
                            .c_str());
  } else {
    std::printf("wrote %s (%d x %d), frame %d\n", args.common.output.c_str(), plot.width,
                plot.height, plot.frame);
  }
  return 0;
}

}  // namespace

void RegisterPlotCommand(CLI::App& app, GlobalOptions& global) {
  auto* plot = app.add_subcommand("plot", "Draw a clip as a PNG: energy, blend or skeleton");
  plot->require_subcommand(1);

  auto e = std::make_shared<EnergyArgs>();
  auto* energy = plot->add_subcommand(
      "energy", "Joint energies sorted, coloured by cluster, edit limits (paper Fig. 2)");
  energy->add_option("source", e->source, "A BVH file, or a stored clip id")->required();
  AddCommon(energy, e->common);
  e->analysis.Register(energy, "Range-of-motion table (as motiondb analyze)");
  energy->callback([e, &global] { global.exit_code = RunEnergy(*e, global); });

  auto b = std::make_shared<BlendPlotArgs>();
  auto* blend = plot->add_subcommand(
      "blend", "One channel of A, B, the plain cut and the blend around the splice (Fig. 4/7)");
  blend->add_option("a", b->a, "Clip A: a BVH file or a stored clip id")->required();
  blend->add_option("b", b->b, "Clip B: a BVH file or a stored clip id")->required();
  AddCommon(blend, b->common);
  blend->add_option("--cut-a", b->cut_a, "Frame of A where B takes over (t0)")->required();
  blend->add_option("--cut-b", b->cut_b, "Frame of B that plays at t0")->required();
  blend->add_option("--before", b->before, "Blend window before t0, frames (>= 1)")
      ->capture_default_str();
  blend->add_option("--after", b->after, "Blend window after t0, frames (>= 1)")
      ->capture_default_str();
  blend->add_flag("--no-align", b->no_align, "Do not align B's horizontal root onto A's");
  blend->add_option("--joint", b->joint,
                    "Joint to plot (default: the one whose channel jumps most at a plain cut)");
  blend->add_option("--channel", b->channel,
                    "Channel to plot, e.g. Zrotation (default: the joint's first rotation)");
  blend->add_option("--margin", b->margin,
                    "Frames shown on each side of the window (default 2 x max(before, after))");
  blend->callback([b, &global] { global.exit_code = RunBlendPlot(*b, global); });

  auto s = std::make_shared<SkeletonArgs>();
  auto* skeleton = plot->add_subcommand(
      "skeleton", "One frame's pose from forward kinematics, front and side views");
  skeleton->add_option("source", s->source, "A BVH file, or a stored clip id")->required();
  AddCommon(skeleton, s->common);
  skeleton->add_option("--frame", s->frame, "Frame to draw (0-based)")->capture_default_str();
  skeleton->add_option("--up", s->up, "Up axis: y or z")->capture_default_str();
  skeleton->add_flag("--labels", s->labels, "Write joint names beside the dots");
  skeleton->callback([s, &global] { global.exit_code = RunSkeleton(*s, global); });
}

}  // namespace motiondb::cli
