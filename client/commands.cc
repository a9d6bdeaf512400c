#include "client/commands.h"

#include <map>
#include <string>

namespace motiondb::cli {

namespace {

// What each command's --json prints (the field names scripts may rely on), shown at the end of
// its --help. Kept beside the header comment of each command file, which says the same.
const std::map<std::string, std::string>& JsonFields() {
  static const std::map<std::string, std::string> fields = {
      {"analyze",
       "{file, frames, frame_time, height (= tree_depth), tree_depth, character_height, rig, "
       "joints: [{name, depth, weight, energy, energy_x, energy_y, energy_z, cluster, canonical, "
       "may_rise, may_fall, lower, upper, speed, scale_min, scale_max, speed_min, speed_max}], "
       "clusters: [{index, joints, energy, stddev}], major, settings}"},
      {"blend",
       "{a, b, a_id, b_id, cut_a, cut_b, before, after, align, frames, frame_time, t1, t0, t2, "
       "quality: {blend_peak, cut_peak, source_a_peak, source_b_peak}, max_offset_difference, "
       "max_offset_joint, auto_cut: {cut_a, cut_b, cost, pairs_compared} | null, output, "
       "stored_id}"},
      {"eval-retrieval", "{dir, clips, unlabelled, labels, order, rerank_k, groups, modes: [...]}"},
      {"plot", "{plot, output, width, height, ...} (see motiondb plot SUBCOMMAND --help)"},
      {"energy", "{plot, output, width, height, k, clusters: [{index, color, joints}], ...}"},
      {"skeleton", "{plot, output, width, height, frame, joints, ...}"},
      {"upload", "one object per file and line: {path, id, name, status, error}"},
      {"list",
       "{clips: [{id, name, frames, frame_time, duration_seconds, joints, channels, "
       "skeleton_id, size_bytes, created_unix_ms, tags, provenance?}], more}"},
      {"show",
       "{clip: {id, name, ...as list}, signature: {version, settings, frames, frame_time, "
       "height (= tree_depth), tree_depth, character_height, rig, joints: [{name, "
       "canonical, depth, weight, energy, energy_xyz, cluster, may_rise, may_fall, lower, "
       "upper, speed, scale_min, scale_max, speed_min, speed_max}], clusters, "
       "major_joints}}"},
      {"delete", "{id, name, deleted}"},
      {"download", "{id, name, path, bytes}"},
      {"stats", "{clips, frames, skeletons, database_bytes, uptime_seconds, version}"},
      {"similar",
       "{query, results: [{id, name, similar, delta_energy, distance, mapping, mirrored}]}"},
      {"recommend",
       "{id, name, major_joints, minor_joints: [{name, cluster, energy, may_rise, "
       "may_fall, lower, upper, scale_min, scale_max}], recommendation}"},
      {"health", "{server, service, status}"},
  };
  return fields;
}

void AddJsonFooters(CLI::App& app) {
  for (CLI::App* cmd : app.get_subcommands({})) {
    const auto it = JsonFields().find(cmd->get_name());
    std::string footer = "\n--json (a global flag, before or after the command) prints ";
    footer += it != JsonFields().end() ? it->second : std::string("machine-readable JSON");
    footer +=
        "\nNumbers that are unbounded or undefined are null. Units: see the proto "
        "(degrees, frames, seconds, file length units).";
    cmd->footer(footer);
    AddJsonFooters(*cmd);
  }
}

}  // namespace

void RegisterAll(CLI::App& app, GlobalOptions& global) {
  // Local commands (no server needed).
  RegisterAnalyzeCommand(app, global);
  RegisterBlendCommand(app, global);
  RegisterEvalRetrievalCommand(app, global);
  RegisterPlotCommand(app, global);
  // Remote commands (talk to motiondbd).
  RegisterUploadCommand(app, global);
  RegisterListCommand(app, global);
  RegisterShowCommand(app, global);
  RegisterDeleteCommand(app, global);
  RegisterDownloadCommand(app, global);
  RegisterStatsCommand(app, global);
  RegisterSimilarCommand(app, global);
  RegisterRecommendCommand(app, global);
  RegisterHealthCommand(app, global);
  AddJsonFooters(app);
}

}  // namespace motiondb::cli
