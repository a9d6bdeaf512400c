// motiondb health: asks the server's standard gRPC health service (grpc.health.v1.Health) and
// exits 0 when it answers SERVING. For container HEALTHCHECKs and scripts.
//
//   motiondb health [--service NAME] [--timeout SECONDS] [--json]
//
// --service "" (the default) asks about the whole server; "motiondb.v1.MotionDb" about the
// service. Prints "SERVING" (or the status, or the error); --json: {server, service, status}.
// Exit codes: 0 SERVING, 1 anything else (NOT_SERVING, unreachable, timeout), 2 bad flags.
#include <cstdio>

#include "client/commands.h"
#include "client/rpc_client.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace motiondb::cli {
namespace {

struct HealthArgs {
  std::string service;
  double timeout = 3;
};

int RunHealth(const HealthArgs& args, const GlobalOptions& global) {
  if (!(args.timeout > 0)) return ReportUsageError("--timeout must be > 0 seconds");
  const std::string address = ServerAddress(global);
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() +
                   std::chrono::milliseconds(static_cast<long long>(args.timeout * 1000)));
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(args.service);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status st = stub->Check(&ctx, req, &resp);
  std::string status;
  if (st.ok()) {
    status = grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status());
  } else {
    status = std::string(GrpcCodeName(st.error_code())) + ": " + st.error_message();
  }
  const bool serving = st.ok() && resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  if (global.json) {
    std::printf("%s\n", nlohmann::json{{"server", address},
                                       {"service", args.service},
                                       {"status", status},
                                       {"serving", serving}}
                            .dump()
                            .c_str());
  } else if (serving) {
    std::printf("SERVING\n");
  } else {
    std::fprintf(stderr, "error: %s: %s\n", address.c_str(), status.c_str());
  }
  return serving ? 0 : 1;
}

}  // namespace

void RegisterHealthCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<HealthArgs>();
  auto* cmd = app.add_subcommand("health", "Exit 0 when the server's gRPC health is SERVING");
  cmd->add_option("--service", args->service, "Service to ask about (default: the whole server)");
  cmd->add_option("--timeout", args->timeout, "Seconds to wait for the answer")
      ->capture_default_str();
  cmd->callback([args, &global] { global.exit_code = RunHealth(*args, global); });
}

}  // namespace motiondb::cli
