// motiondb: the command-line client. Each subcommand lives in its own *_command.cc file.
#include <CLI/CLI.hpp>

#include "client/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"motiondb: motion-capture clip database client"};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--json, --server, --token, ...) may also come after it
  motiondb::cli::GlobalOptions global;
  motiondb::cli::AddGlobalOptions(app, global);
  motiondb::cli::RegisterAll(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return global.exit_code;
}
