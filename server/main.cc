// motiondbd: the motiondb gRPC daemon.
//
//   motiondbd [--listen 127.0.0.1:50051] [--db ./motiondb.sqlite] [--config FILE]
//             [--log-format text|json] [--log-level info] [--max-clip-bytes N] ...
//
// Settings: flags > MOTIONDB_* environment > config file (JSON, see server/config.h) >
// defaults. SIGTERM or SIGINT shut it down gracefully: health turns NOT_SERVING, in-flight calls
// get shutdown_grace_seconds to finish, the database closes, and the process exits 0.
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "server/config.h"
#include "server/logging.h"
#include "server/server.h"

namespace {

std::string FlagName(const std::string& key) {
  std::string out = "--" + key;
  for (char& c : out) {
    if (c == '_') c = '-';
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace motiondb::server;
  // Block the shutdown signals before any thread exists, so every thread (gRPC's included)
  // inherits the mask and only sigwait below receives them: no async handler runs at all.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  CLI::App app{"motiondbd: the motiondb gRPC daemon"};
  std::string config_path;
  app.add_option("--config", config_path,
                 "JSON config file (default: $MOTIONDB_CONFIG); see server/config.h");
  std::map<std::string, std::string> flag_values;
  std::map<std::string, CLI::Option*> flag_options;
  for (const auto& key : ConfigKeys()) {
    flag_options[key] = app.add_option(FlagName(key), flag_values[key],
                                       "setting " + key + " (env MOTIONDB_" + key + ")");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  ConfigSources sources;
  if (config_path.empty()) {
    if (const char* env = std::getenv("MOTIONDB_CONFIG"); env && *env) config_path = env;
  }
  if (!config_path.empty()) {
    auto file = LoadConfigFile(config_path);
    if (!file.ok()) {
      std::fprintf(stderr, "motiondbd: %s\n", file.status().ToString().c_str());
      return 2;
    }
    sources.file = std::move(file).value();
  }
  sources.env = ConfigFromEnvironment([](const char* name) { return std::getenv(name); });
  for (const auto& [key, opt] : flag_options) {
    if (opt->count() > 0) sources.flags[key] = flag_values[key];
  }
  auto config = ResolveConfig(sources);
  if (!config.ok()) {
    std::fprintf(stderr, "motiondbd: %s\n", config.status().ToString().c_str());
    return 2;
  }
  auto log = Log::Create(config->log_format, config->log_level);
  if (!log.ok()) {
    std::fprintf(stderr, "motiondbd: %s\n", log.status().ToString().c_str());
    return 2;
  }
  Log& logger = **log;

  auto daemon = Daemon::Start(*config, logger);
  if (!daemon.ok()) {
    logger.Error("start_failed", {{"error", daemon.status().ToString()}});
    return 1;
  }
  logger.Info("listening", {{"address", config->listen},
                            {"port", (*daemon)->port()},
                            {"db", config->db},
                            {"version", MOTIONDB_VERSION},
                            {"max_clip_bytes", config->max_clip_bytes},
                            {"max_message_bytes", config->max_message_bytes},
                            {"max_frames", config->max_frames}});

  int sig = 0;
  while (sigwait(&signals, &sig) != 0) {
  }
  logger.Info("shutting_down", {{"signal", sig == SIGTERM ? "SIGTERM" : "SIGINT"},
                                {"grace_seconds", config->shutdown_grace_seconds}});
  (*daemon)->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::seconds(config->shutdown_grace_seconds));
  daemon->reset();
  logger.Info("stopped");
  logger.Flush();
  return 0;
}
