// motiondb stats: what the server holds. --json: {clips, frames, skeletons, database_bytes,
// uptime_seconds, version, server}.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

int RunStats(const GlobalOptions& global) {
  auto stub = MakeStub(global);
  v1::GetStatsResponse resp;
  auto ctx = MakeContext();
  grpc::Status st = stub->GetStats(ctx.get(), v1::GetStatsRequest(), &resp);
  if (!st.ok()) return ReportRpcError(st, global);
  if (global.json) {
    std::printf("%s\n", nlohmann::json{{"clips", resp.clips()},
                                       {"frames", resp.frames()},
                                       {"skeletons", resp.skeletons()},
                                       {"database_bytes", resp.database_bytes()},
                                       {"uptime_seconds", resp.uptime_seconds()},
                                       {"version", resp.version()},
                                       {"server", ServerAddress(global)}}
                            .dump(2)
                            .c_str());
    return 0;
  }
  std::printf("server:     %s (motiondbd %s, up %.0f s)\n", ServerAddress(global).c_str(),
              resp.version().c_str(), resp.uptime_seconds());
  std::printf("clips:      %lld\nframes:     %lld\nskeletons:  %lld\ndatabase:   %lld bytes\n",
              static_cast<long long>(resp.clips()), static_cast<long long>(resp.frames()),
              static_cast<long long>(resp.skeletons()),
              static_cast<long long>(resp.database_bytes()));
  return 0;
}

}  // namespace

void RegisterStatsCommand(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("stats", "Show what the server holds");
  cmd->callback([&global] { global.exit_code = RunStats(global); });
}

}  // namespace motiondb::cli
