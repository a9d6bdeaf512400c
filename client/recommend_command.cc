// motiondb recommend CLIP (id, id prefix or name): which joints to edit (major: for a different
// motion; minor within their limits: for a similar one). --json: {id, name, major_joints,
// minor_joints: [{name, cluster, energy, may_rise, may_fall, lower, upper, scale_min, scale_max}],
// recommendation}.
#include <cmath>
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

int RunRecommend(const std::string& id, const GlobalOptions& global) {
  auto stub = MakeStub(global);
  v1::RecommendEditsRequest req;
  req.set_id(id);
  v1::RecommendEditsResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->RecommendEdits(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (global.json) {
    nlohmann::json minors = nlohmann::json::array();
    for (const auto& m : resp.minor_joints()) {
      minors.push_back({{"name", m.name()},
                        {"cluster", m.cluster()},
                        {"energy", Num(m.energy())},
                        {"may_rise", Num(m.limit().may_rise())},
                        {"may_fall", Num(m.limit().may_fall())},
                        {"lower", Num(m.limit().lower())},
                        {"upper", Num(m.limit().upper())},
                        {"scale_min", m.energy() > 0 ? Num(m.limit().lower() / m.energy())
                                                     : nlohmann::json(nullptr)},
                        {"scale_max", m.energy() > 0 ? Num(m.limit().upper() / m.energy())
                                                     : nlohmann::json(nullptr)}});
    }
    nlohmann::json j = {{"id", resp.clip().id()},
                        {"name", resp.clip().name()},
                        {"major_joints", std::vector<std::string>(resp.major_joints().begin(),
                                                                  resp.major_joints().end())},
                        {"minor_joints", minors},
                        {"recommendation", resp.recommendation()}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s\n\n", ClipLabel(resp.clip().id(), resp.clip().name()).c_str());
  std::string majors;
  for (const auto& m : resp.major_joints()) majors += (majors.empty() ? "" : ", ") + m;
  std::printf("major joints (edit for a different motion): %s\n\n", majors.c_str());
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : resp.minor_joints()) {
    // Energy is proportional to angular speed: the limits scale the joint's motion by
    // lower/E .. upper/E (client/signature_report.h).
    const double e = m.energy();
    auto scale = [&](double limit) {
      if (!(e > 0)) return std::string("-");
      if (std::isinf(limit)) return std::string("unbounded");
      return FormatDouble(limit / e, 2);
    };
    rows.push_back({m.name(), std::to_string(m.cluster()), FormatDouble(e, 4),
                    FormatDouble(m.limit().lower(), 4) + ".." +
                        (std::isinf(m.limit().upper()) ? std::string("unbounded")
                                                       : FormatDouble(m.limit().upper(), 4)),
                    scale(m.limit().lower()) + ".." + scale(m.limit().upper())});
  }
  std::printf("minor joints (edit within these limits for a similar motion):\n");
  std::fputs(
      FormatTable({"JOINT", "CLUSTER", "ENERGY", "ENERGY_RANGE", "MOTION_SCALE"}, rows).c_str(),
      stdout);
  std::printf(
      "\nMOTION_SCALE: the factor by which the joint's motion may be scaled (energy is "
      "proportional to\nangular speed); `motiondb show` also gives it in degrees per "
      "second.\n");
  return 0;
}

}  // namespace

void RegisterRecommendCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("recommend", "Recommend which joints to edit");
  cmd->add_option("clip", *id, "The clip: its id, an id prefix (>= 6 hex digits) or its name")
      ->required();
  cmd->callback([id, &global] { global.exit_code = RunRecommend(*id, global); });
}

}  // namespace motiondb::cli
