#include "client/commands.h"

namespace motiondb::cli {

void AddGlobalOptions(CLI::App& app, GlobalOptions& global) {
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
}

}  // namespace motiondb::cli
