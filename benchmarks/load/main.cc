// motiondb-bench: load tools against a running motiondbd. `similar` measures FindSimilar
// latency under concurrent load, `upload` the ingest rate; both take the connection options of
// the motiondb client (--server, --token, TLS) and print JSON with --json. scripts/bench.sh and
// benchmarks/*.sh run them; BENCHMARKS.md holds their figures.
#include <CLI/CLI.hpp>

#include "benchmarks/load/load_commands.h"

int main(int argc, char** argv) {
  CLI::App app{"motiondb-bench: load and ingest benchmarks against a running motiondbd"};
  app.require_subcommand(1);
  app.fallthrough();  // global options may also come after the subcommand
  motiondb::cli::GlobalOptions global;
  motiondb::cli::AddGlobalOptions(app, global);
  motiondb::cli::RegisterBenchSimilarCommand(app, global);
  motiondb::cli::RegisterBenchUploadCommand(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return global.exit_code;
}
