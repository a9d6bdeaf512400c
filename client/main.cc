// motiondb: the command-line client. Each subcommand lives in its own *_command.cc file.
#include <CLI/CLI.hpp>

#include "client/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"motiondb: motion-capture clip database client"};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--json, --server, --token, ...) may also come after it
  motiondb::cli::GlobalOptions global;
  app.add_option("--server", global.server,
                 "Server address (default: $MOTIONDB_SERVER, else 127.0.0.1:50051)");
  app.add_flag("--json", global.json, "Print machine-readable JSON");
  // Security of remote commands; each also reads a MOTIONDB_* variable (client/commands.h).
  app.add_option("--token", global.token,
                 "Bearer token (default: $MOTIONDB_TOKEN; prefer the variable: arguments are "
                 "visible to other local users)");
  app.add_option("--ca-cert", global.ca_cert,
                 "PEM CA certificate to verify the server with; turns TLS on ($MOTIONDB_CA_CERT)");
  app.add_option("--client-cert", global.client_cert,
                 "PEM client certificate for mutual TLS ($MOTIONDB_CLIENT_CERT)");
  app.add_option("--client-key", global.client_key,
                 "PEM private key of --client-cert ($MOTIONDB_CLIENT_KEY)");
  app.add_option("--tls-server-name", global.tls_server_name,
                 "Name the server's certificate must carry, when it is not the --server host "
                 "($MOTIONDB_TLS_SERVER_NAME)");
  app.add_flag("--tls", global.tls, "Use TLS with the system's CA roots (no --ca-cert)");
  motiondb::cli::RegisterAll(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return global.exit_code;
}
