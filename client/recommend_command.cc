// motiondb recommend ID: which joints to edit (major: for a different motion; minor within
// their limits: for a similar one). --json: {id, name, major_joints, minor_joints: [{name,
// cluster, energy, may_rise, may_fall}], recommendation}.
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
                        {"may_fall", Num(m.limit().may_fall())}});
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
  std::printf("%s (%s)\n\n", resp.clip().name().c_str(), resp.clip().id().c_str());
  std::string majors;
  for (const auto& m : resp.major_joints()) majors += (majors.empty() ? "" : ", ") + m;
  std::printf("major joints (edit for a different motion): %s\n\n", majors.c_str());
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : resp.minor_joints()) {
    rows.push_back({m.name(), std::to_string(m.cluster()), FormatDouble(m.energy()),
                    "+" + FormatDouble(m.limit().may_rise()),
                    "-" + FormatDouble(m.limit().may_fall())});
  }
  std::printf("minor joints (edit within these limits for a similar motion):\n");
  std::fputs(FormatTable({"JOINT", "CLUSTER", "ENERGY", "MAY_RISE", "MAY_FALL"}, rows).c_str(),
             stdout);
  return 0;
}

}  // namespace

void RegisterRecommendCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("recommend", "Recommend which joints to edit");
  cmd->add_option("id", *id, "Clip id")->required();
  cmd->callback([id, &global] { global.exit_code = RunRecommend(*id, global); });
}

}  // namespace motiondb::cli
