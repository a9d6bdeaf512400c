// motiondb: the command-line client. Each subcommand lives in its own *_command.cc file.
#include <CLI/CLI.hpp>

#include "client/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"motiondb: motion-capture clip database client"};
  app.require_subcommand(1);
  app.fallthrough();  // --json and --server may also come after the subcommand
  motiondb::cli::GlobalOptions global;
  app.add_option("--server", global.server,
                 "Server address (default: $MOTIONDB_SERVER, else 127.0.0.1:50051)");
  app.add_flag("--json", global.json, "Print machine-readable JSON");
  motiondb::cli::RegisterAll(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return global.exit_code;
}
