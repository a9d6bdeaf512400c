// motiondb delete ID: deletes a stored clip. --json: {id, deleted: true}.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

int RunDelete(const std::string& id, const GlobalOptions& global) {
  auto stub = MakeStub(global);
  v1::DeleteClipRequest req;
  req.set_id(id);
  v1::DeleteClipResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->DeleteClip(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (global.json) {
    std::printf("%s\n", nlohmann::json{{"id", id}, {"deleted", true}}.dump().c_str());
  } else {
    std::printf("deleted %s\n", id.c_str());
  }
  return 0;
}

}  // namespace

void RegisterDeleteCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("delete", "Delete a stored clip");
  cmd->add_option("id", *id, "Clip id")->required();
  cmd->callback([id, &global] { global.exit_code = RunDelete(*id, global); });
}

}  // namespace motiondb::cli
