// motiondb list [--limit N] [--tag K=V]... [--name-prefix P]
// Follows the server's paging itself. --json: {clips: [ClipJson...]}, ordered by name then id.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

struct ListArgs {
  int limit = 0;  // 0 = all
  std::vector<std::string> tags;
  std::string name_prefix;
};

int RunList(const ListArgs& args, const GlobalOptions& global) {
  if (args.limit < 0) return ReportUsageError("--limit must be >= 0");
  v1::ListClipsRequest req;
  std::map<std::string, std::string> tags;
  std::string bad;
  if (!ParseTags(args.tags, &tags, &bad)) {
    return ReportUsageError("--tag expects K=V, got \"" + bad + "\"");
  }
  for (const auto& [k, v] : tags) (*req.mutable_tags())[k] = v;
  req.set_name_prefix(args.name_prefix);
  auto stub = MakeStub(global);
  std::vector<v1::ClipInfo> clips;
  while (true) {
    int want = 1000;
    if (args.limit > 0) want = std::min<int>(want, args.limit - static_cast<int>(clips.size()));
    req.set_page_size(want);
    v1::ListClipsResponse resp;
    auto ctx = MakeContext();
    grpc::Status st = stub->ListClips(ctx.get(), req, &resp);
    if (!st.ok()) return ReportRpcError(st, global);
    for (const auto& c : resp.clips()) clips.push_back(c);
    if (resp.next_page_token().empty()) break;
    if (args.limit > 0 && static_cast<int>(clips.size()) >= args.limit) break;
    req.set_page_token(resp.next_page_token());
  }
  if (args.limit > 0 && static_cast<int>(clips.size()) > args.limit) clips.resize(args.limit);
  if (global.json) {
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& c : clips) arr.push_back(ClipJson(c));
    std::printf("%s\n", nlohmann::json{{"clips", arr}}.dump(2).c_str());
    return 0;
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& c : clips) {
    rows.push_back({c.id(), c.name(), std::to_string(c.frames()),
                    FormatDouble(c.frame_time() > 0 ? 1.0 / c.frame_time() : 0.0, 1),
                    std::to_string(c.joints()), FormatTags(c.tags())});
  }
  std::fputs(FormatTable({"ID", "NAME", "FRAMES", "FPS", "JOINTS", "TAGS"}, rows).c_str(), stdout);
  std::printf("%zu clips\n", clips.size());
  return 0;
}

}  // namespace

void RegisterListCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<ListArgs>();
  auto* cmd = app.add_subcommand("list", "List stored clips");
  cmd->add_option("--limit", args->limit, "At most N clips (default: all)");
  cmd->add_option("--tag", args->tags, "Only clips with tag K=V (repeatable; all must match)");
  cmd->add_option("--name-prefix", args->name_prefix, "Only clips whose name starts with P");
  cmd->callback([args, &global] { global.exit_code = RunList(*args, global); });
}

}  // namespace motiondb::cli
