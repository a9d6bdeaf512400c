// motiondb show CLIP: a clip's metadata, signature (per-joint energies), joint groups and edit
// limits (client/signature_report.h: in energy units, as motion scale factors, in deg/s).
// --json: {clip: ClipJson, signature: {version, settings {energy_mode, normalization,
// clusters}, frames, frame_time, height (= tree_depth, the joint-tree depth H), tree_depth,
// character_height, rig, joints: [{name, canonical, depth, weight, energy, energy_xyz, cluster,
// may_rise, may_fall, lower, upper, speed, scale_min, scale_max, speed_min, speed_max}],
// clusters: [{joints, energy, stddev}], major_joints}}; null = unbounded or undefined.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"
#include "client/signature_report.h"

namespace motiondb::cli {
namespace {

SignatureView ViewOf(const v1::ClipInfo& c, const v1::Signature& s) {
  SignatureView v;
  v.title = ClipLabel(c.id(), c.name());
  v.frames = s.frames();
  v.frame_time = s.frame_time();
  v.tree_depth = s.height();
  v.character_height = s.character_height();
  v.rig = s.rig();
  v.energy_mode = EnergyModeText(s.settings().energy_mode());
  v.normalization = NormalizationText(s.settings().normalization());
  v.version = s.version();
  v.motion = s.major_joints_size() > 0;  // a clip without motion has no major group
  for (const auto& j : s.joints()) {
    SignatureView::Joint x;
    x.name = j.name();
    x.canonical = j.canonical();
    x.depth = j.depth();
    x.weight = j.weight();
    x.energy = j.energy();
    x.energy_xyz = {j.energy_x(), j.energy_y(), j.energy_z()};
    x.cluster = j.cluster();
    x.lower = j.limit().lower();
    x.upper = j.limit().upper();
    v.joints.push_back(x);
  }
  for (const auto& c2 : s.clusters()) {
    v.clusters.push_back({{c2.joints().begin(), c2.joints().end()}, c2.energy(), c2.stddev()});
  }
  return v;
}

nlohmann::json SignatureJson(const SignatureView& v, const v1::Signature& s) {
  nlohmann::json joints = nlohmann::json::array();
  for (std::size_t i = 0; i < v.joints.size(); ++i) {
    const auto& j = s.joints(static_cast<int>(i));
    nlohmann::json one = {{"name", j.name()},
                          {"canonical", j.canonical()},
                          {"depth", j.depth()},
                          {"weight", j.weight()},
                          {"energy", Num(j.energy())},
                          {"energy_xyz", {Num(j.energy_x()), Num(j.energy_y()), Num(j.energy_z())}},
                          {"cluster", j.cluster()},
                          {"may_rise", Num(j.limit().may_rise())},
                          {"may_fall", Num(j.limit().may_fall())}};
    for (const auto& [k, x] : LimitsFields(v, v.joints[i])) one[k] = Num(x);
    joints.push_back(one);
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
       {{"energy_mode", v.energy_mode},
        {"normalization", v.normalization},
        {"clusters", s.settings().clusters()}}},
      {"frames", s.frames()},
      {"frame_time", s.frame_time()},
      {"height", s.height()},
      {"tree_depth", s.height()},
      {"character_height", s.character_height()},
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
  const auto& c = resp.clip();
  const SignatureView view = ViewOf(c, resp.signature());
  if (global.json) {
    nlohmann::json j = {{"clip", ClipJson(c)},
                        {"signature", SignatureJson(view, resp.signature())}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("id:               %s\n", c.id().c_str());
  std::printf("joints:           %d (%d channels), %lld bytes\n", c.joints(), c.channels(),
              static_cast<long long>(c.size_bytes()));
  std::printf("tags:             %s\n", FormatTags(c.tags()).c_str());
  if (c.has_provenance()) {
    // Parents by short id and name (a deleted parent by its id alone).
    std::string parents;
    for (const auto& p : c.provenance().parent_ids()) {
      v1::GetClipRequest get;
      get.set_id(p);
      v1::GetClipResponse parent;
      auto c2 = MakeContext();
      const bool found = stub->GetClip(c2.get(), get, &parent).ok();
      parents += (parents.empty() ? "" : ", ") +
                 (found ? ClipLabel(p, parent.clip().name()) : ShortId(p) + " (deleted)");
    }
    std::printf("made by:          %s of %s\n", c.provenance().operation().c_str(),
                parents.c_str());
  }
  PrintSignatureReport(view);
  return 0;
}

}  // namespace

void RegisterShowCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("show", "Show a clip's metadata, signature and joint groups");
  cmd->add_option("clip", *id, "The clip: its id, an id prefix (>= 6 hex digits) or its name")
      ->required();
  cmd->callback([id, &global] { global.exit_code = RunShow(*id, global); });
}

}  // namespace motiondb::cli
