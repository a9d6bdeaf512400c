// motiondb show ID: a clip's metadata, signature (per-joint energies) and joint groups.
// --json: {clip: ClipJson, signature: {version, settings, frames, frame_time, height, rig,
// joints: [{name, canonical, depth, weight, energy, cluster, may_rise, may_fall}],
// clusters: [{joints, energy, stddev}], major_joints}}.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

nlohmann::json SignatureJson(const v1::Signature& s) {
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& j : s.joints()) {
    joints.push_back({{"name", j.name()},
                      {"canonical", j.canonical()},
                      {"depth", j.depth()},
                      {"weight", j.weight()},
                      {"energy", Num(j.energy())},
                      {"energy_xyz", {Num(j.energy_x()), Num(j.energy_y()), Num(j.energy_z())}},
                      {"cluster", j.cluster()},
                      {"may_rise", Num(j.limit().may_rise())},
                      {"may_fall", Num(j.limit().may_fall())}});
  }
  nlohmann::json clusters = nlohmann::json::array();
  for (const auto& c : s.clusters()) {
    clusters.push_back({{"joints", std::vector<std::string>(c.joints().begin(), c.joints().end())},
                        {"energy", Num(c.energy())},
                        {"stddev", Num(c.stddev())}});
  }
  return {
      {"version", s.version()},
      {"settings",
       {{"energy_mode", v1::EnergyMode_Name(s.settings().energy_mode())},
        {"normalization", v1::Normalization_Name(s.settings().normalization())},
        {"clusters", s.settings().clusters()}}},
      {"frames", s.frames()},
      {"frame_time", s.frame_time()},
      {"height", s.height()},
      {"rig", s.rig()},
      {"joints", joints},
      {"clusters", clusters},
      {"major_joints", std::vector<std::string>(s.major_joints().begin(), s.major_joints().end())}};
}

int RunShow(const std::string& id, const GlobalOptions& global) {
  auto stub = MakeStub(global);
  v1::GetClipRequest req;
  req.set_id(id);
  req.set_include_signature(true);
  v1::GetClipResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->GetClip(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (global.json) {
    nlohmann::json j = {{"clip", ClipJson(resp.clip())},
                        {"signature", SignatureJson(resp.signature())}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  const auto& c = resp.clip();
  const auto& s = resp.signature();
  std::printf("id:         %s\nname:       %s\nframes:     %d (%.4f s per frame, %.3f s)\n",
              c.id().c_str(), c.name().c_str(), c.frames(), c.frame_time(), c.duration_seconds());
  std::printf("joints:     %d (%d channels), rig %s, height %d\nsize:       %lld bytes\n",
              c.joints(), c.channels(), s.rig().c_str(), s.height(),
              static_cast<long long>(c.size_bytes()));
  std::printf("tags:       %s\n", FormatTags(c.tags()).c_str());
  if (c.has_provenance()) {
    std::string parents;
    for (const auto& p : c.provenance().parent_ids()) parents += " " + p;
    std::printf("made by:    %s from%s\n", c.provenance().operation().c_str(), parents.c_str());
  }
  std::printf("signature:  v%d %s %s, %d clusters\n\n", s.version(),
              v1::EnergyMode_Name(s.settings().energy_mode()).c_str(),
              v1::Normalization_Name(s.settings().normalization()).c_str(), s.clusters_size());
  std::vector<std::vector<std::string>> rows;
  for (const auto& j : s.joints()) {
    rows.push_back({j.name(), j.canonical(), std::to_string(j.weight()), FormatDouble(j.energy()),
                    std::to_string(j.cluster()) + (j.cluster() == 0 ? " (major)" : ""),
                    "+" + FormatDouble(j.limit().may_rise()),
                    "-" + FormatDouble(j.limit().may_fall())});
  }
  std::fputs(
      FormatTable({"JOINT", "CANONICAL", "W", "ENERGY", "CLUSTER", "MAY_RISE", "MAY_FALL"}, rows)
          .c_str(),
      stdout);
  std::printf("\n");
  for (int i = 0; i < s.clusters_size(); ++i) {
    const auto& cl = s.clusters(i);
    std::printf("cluster %d: EC %s, sigma %s, %d joints\n", i, FormatDouble(cl.energy()).c_str(),
                FormatDouble(cl.stddev()).c_str(), cl.joints_size());
  }
  return 0;
}

}  // namespace

void RegisterShowCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("show", "Show a clip's metadata, signature and joint groups");
  cmd->add_option("id", *id, "Clip id")->required();
  cmd->callback([id, &global] { global.exit_code = RunShow(*id, global); });
}

}  // namespace motiondb::cli
