// The motiondb subcommands. Each lives in its own file (analyze_command.cc, ...) and adds
// itself to the app in RegisterAll (commands.cc). A command's callback stores its exit code in
// GlobalOptions::exit_code: 0 success, 1 partial failure (e.g. some uploads failed), 2 bad input.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace motiondb::cli {

struct GlobalOptions {
  std::string server;  // empty: $MOTIONDB_SERVER, else 127.0.0.1:50051
  bool json = false;
  int exit_code = 0;
  // Security of remote commands (README "Security"); each empty falls back to its MOTIONDB_*
  // environment variable. A token is sent as "authorization: Bearer <token>" on every call.
  std::string token;            // $MOTIONDB_TOKEN
  std::string ca_cert;          // $MOTIONDB_CA_CERT: PEM CA that signed the server's certificate
  std::string client_cert;      // $MOTIONDB_CLIENT_CERT: PEM certificate for mutual TLS
  std::string client_key;       // $MOTIONDB_CLIENT_KEY: its PEM private key
  std::string tls_server_name;  // $MOTIONDB_TLS_SERVER_NAME: name to verify instead of the host
  bool tls = false;             // TLS with the system's roots (implied by ca_cert / client_cert)
};

// The options every command takes (--server, --json, --token, TLS), on `app`; used by motiondb
// and by motiondb-bench (benchmarks/load/).
void AddGlobalOptions(CLI::App& app, GlobalOptions& global);

void RegisterAll(CLI::App& app, GlobalOptions& global);

// One line per command file; keep in the order they appear in --help.
void RegisterAnalyzeCommand(CLI::App& app, GlobalOptions& global);
void RegisterBlendCommand(CLI::App& app, GlobalOptions& global);
void RegisterEvalRetrievalCommand(CLI::App& app, GlobalOptions& global);
void RegisterPlotCommand(CLI::App& app, GlobalOptions& global);  // local files or stored ids
// Remote commands (talk to motiondbd; client/rpc_client.h).
void RegisterUploadCommand(CLI::App& app, GlobalOptions& global);
void RegisterListCommand(CLI::App& app, GlobalOptions& global);
void RegisterShowCommand(CLI::App& app, GlobalOptions& global);
void RegisterDeleteCommand(CLI::App& app, GlobalOptions& global);
void RegisterDownloadCommand(CLI::App& app, GlobalOptions& global);
void RegisterStatsCommand(CLI::App& app, GlobalOptions& global);
void RegisterSimilarCommand(CLI::App& app, GlobalOptions& global);
void RegisterRecommendCommand(CLI::App& app, GlobalOptions& global);
void RegisterHealthCommand(CLI::App& app, GlobalOptions& global);

}  // namespace motiondb::cli
