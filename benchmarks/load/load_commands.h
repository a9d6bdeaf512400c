// The subcommands of motiondb-bench, the load tools that drive a running motiondbd over gRPC
// (benchmarks/load/main.cc). They share the client's connection options (client/commands.h).
#pragma once

#include <CLI/CLI.hpp>

#include "client/commands.h"

namespace motiondb::cli {

// motiondb-bench similar: FindSimilar latency under load (similar_command.cc).
void RegisterBenchSimilarCommand(CLI::App& app, GlobalOptions& global);
// motiondb-bench upload: the ingest benchmark (upload_command.cc).
void RegisterBenchUploadCommand(CLI::App& app, GlobalOptions& global);

}  // namespace motiondb::cli
