// motiondb delete CLIP [--force]: deletes a stored clip (by id, id prefix or name). A clip that
// stored blends were made from is refused (naming them) unless --force; the blends are kept.
// --json: {id, name, deleted: true}.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

int RunDelete(const std::string& handle, bool force, const GlobalOptions& global) {
  auto stub = MakeStub(global);
  // Resolve the handle first, so the answer names the clip that was deleted.
  v1::GetClipRequest get;
  get.set_id(handle);
  v1::GetClipResponse info;
  {
    auto ctx = MakeContext();
    grpc::Status st = stub->GetClip(ctx.get(), get, &info);
    if (!st.ok()) return ReportRpcError(st, global);
  }
  const std::string& id = info.clip().id();
  v1::DeleteClipRequest req;
  req.set_id(id);
  req.set_force(force);
  v1::DeleteClipResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->DeleteClip(ctx.get(), req, &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (global.json) {
    std::printf(
        "%s\n",
        nlohmann::json{{"id", id}, {"name", info.clip().name()}, {"deleted", true}}.dump().c_str());
  } else {
    std::printf("deleted %s\n", ClipLabel(id, info.clip().name()).c_str());
  }
  return 0;
}

}  // namespace

void RegisterDeleteCommand(CLI::App& app, GlobalOptions& global) {
  auto id = std::make_shared<std::string>();
  auto force = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("delete", "Delete a stored clip");
  cmd->add_option("clip", *id, "The clip: its id, an id prefix (>= 6 hex digits) or its name")
      ->required();
  cmd->add_flag("--force", *force,
                "Delete it even when stored blends were made from it (they are kept)");
  cmd->callback([id, force, &global] { global.exit_code = RunDelete(*id, *force, global); });
}

}  // namespace motiondb::cli
