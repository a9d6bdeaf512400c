// motiondb download CLIP -o FILE (CLIP: id, id prefix or name): writes the clip's BVH bytes (as
// uploaded) to FILE. The file is written beside FILE under a temporary name and renamed, so a
// failed download leaves no partial FILE. --json: {id, name, path, bytes}.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "client/commands.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

struct DownloadArgs {
  std::string id;
  std::string output;
};

int RunDownload(const DownloadArgs& args, const GlobalOptions& global) {
  auto stub = MakeStub(global);
  std::string bytes;
  v1::ClipInfo info;
  grpc::Status st = DownloadClip(*stub, args.id, &bytes, &info);
  if (!st.ok()) return ReportRpcError(st, global);
  const std::filesystem::path tmp = args.output + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      std::fprintf(stderr, "error: cannot write %s\n", args.output.c_str());
      return 1;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, args.output, ec);
  if (ec) {
    std::fprintf(stderr, "error: cannot write %s: %s\n", args.output.c_str(), ec.message().c_str());
    return 1;
  }
  if (global.json) {
    std::printf("%s\n", nlohmann::json{{"id", info.id()},
                                       {"name", info.name()},
                                       {"path", args.output},
                                       {"bytes", bytes.size()}}
                            .dump()
                            .c_str());
  } else {
    std::printf("wrote %s (%zu bytes) to %s\n", ClipLabel(info.id(), info.name()).c_str(),
                bytes.size(), args.output.c_str());
  }
  return 0;
}

}  // namespace

void RegisterDownloadCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<DownloadArgs>();
  auto* cmd = app.add_subcommand("download", "Download a stored clip's BVH");
  cmd->add_option("clip", args->id, "The clip: its id, an id prefix (>= 6 hex digits) or its name")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output file")->required();
  cmd->callback([args, &global] { global.exit_code = RunDownload(*args, global); });
}

}  // namespace motiondb::cli
