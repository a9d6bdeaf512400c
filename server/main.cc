// motiondbd: the motiondb gRPC daemon.
//
//   motiondbd [--listen 127.0.0.1:50051] [--db ./motiondb.sqlite] [--config FILE]
//             [--log-format text|json] [--log-level info] [--max-clip-bytes N] ...
//             [--tls-cert PEM --tls-key PEM [--tls-client-ca PEM]] [--tokens-file JSON]
//             [--insecure]
//   motiondbd token new --name NAME --role read|write|admin [--json]
//   motiondbd token hash            (reads a secret on stdin, prints its SHA-256)
//
// `token new` prints a fresh secret once and the entry to add to the tokens file (auth.h);
// the daemon never stores or logs the secret itself.
//
// Settings: flags > MOTIONDB_* environment > config file (JSON, see server/config.h) >
// defaults. SIGTERM or SIGINT shut it down gracefully: health turns NOT_SERVING, in-flight calls
// get shutdown_grace_seconds to finish, the database closes, and the process exits 0.
#include <malloc.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "server/auth.h"
#include "server/config.h"
#include "server/logging.h"
#include "server/server.h"
#include "storage/open_repository.h"

namespace {

// `motiondbd token ...`: 0 on success, 2 on bad usage, 1 if no random bytes are available.
int RunTokenCommand(int argc, char** argv) {
  using namespace motiondb::server;
  CLI::App app{"motiondbd token: make bearer tokens for the tokens file"};
  app.require_subcommand(1);
  std::string name;
  std::string role_name;
  bool json = false;
  auto* make = app.add_subcommand("new", "Print a new secret once and its tokens-file entry");
  make->add_option("--name", name, "Name shown in the call log (A-Z a-z 0-9 _ . @ : -)")
      ->required();
  make->add_option("--role", role_name, "read | write | admin")->required();
  make->add_flag("--json", json, "Print {name, role, secret, sha256, entry} as JSON");
  auto* hash = app.add_subcommand("hash", "Read a secret on stdin, print its SHA-256 (hex)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (hash->parsed()) {
    std::string secret((std::istreambuf_iterator<char>(std::cin)),
                       std::istreambuf_iterator<char>());
    while (!secret.empty() && (secret.back() == '\n' || secret.back() == '\r')) secret.pop_back();
    if (secret.empty()) {
      std::fprintf(stderr, "motiondbd token hash: no secret on stdin\n");
      return 2;
    }
    std::printf("%s\n", TokenHashHex(secret).c_str());
    return 0;
  }
  auto role = ParseRole(role_name);
  if (!role.ok()) {
    std::fprintf(stderr, "motiondbd token new: --role: %s\n", role.status().message().c_str());
    return 2;
  }
  // Check the name the way the tokens file will, before printing a secret nobody can use.
  nlohmann::json entry = {{"name", name}, {"role", RoleName(*role)}, {"sha256", ""}};
  auto secret = NewTokenSecret();
  if (!secret.ok()) {
    std::fprintf(stderr, "motiondbd token new: %s\n", secret.status().message().c_str());
    return 1;
  }
  entry["sha256"] = TokenHashHex(*secret);
  auto check = TokenTable::Parse(nlohmann::json{{"tokens", {entry}}}.dump());
  if (!check.ok()) {
    std::fprintf(stderr, "motiondbd token new: %s\n", check.status().message().c_str());
    return 2;
  }
  if (json) {
    std::printf("%s\n", nlohmann::json{{"name", name},
                                       {"role", RoleName(*role)},
                                       {"secret", *secret},
                                       {"sha256", entry["sha256"]},
                                       {"entry", entry}}
                            .dump()
                            .c_str());
  } else {
    std::printf(
        "secret (shown only now; give it to the client as --token or MOTIONDB_TOKEN):\n"
        "  %s\n"
        "add this entry to the \"tokens\" array of the tokens file:\n"
        "  %s\n",
        secret->c_str(), entry.dump().c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace motiondb::server;
  if (argc >= 2 && std::string(argv[1]) == "token") return RunTokenCommand(argc - 1, argv + 1);
  // Uploads allocate and free buffers of a clip's size (chunks, parsed frames, smoothed copy,
  // motion blob) on every call. glibc's defaults hand each such block back to the kernel and
  // page-fault it in again on the next upload: a third of the daemon's CPU on large clips here
  // (issue #6, BENCHMARKS.md "Ingest"). Keep blocks up to 64 MB in the heap and up to 128 MB of
  // free heap per arena; memory stays bounded by the concurrent uploads' peak.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
  mallopt(M_TOP_PAD, 16 << 20);
  // Two malloc arenas instead of glibc's 8 per core. A thread arena's free top is never handed
  // back by malloc_trim (only the main arena's is) nor by free() below M_TRIM_THRESHOLD, so
  // every gRPC thread that buffered an upload kept its few MB resident after the upload ended:
  // 24 idle streams of 4 MB closed by the watchdog left 80-100 MB above the daemon's start with
  // the default arenas, 1-50 MB with two (tests/integration/upload_limits_test.cc). Small
  // allocations stay per thread (tcache); large ones are few per upload, so two are enough.
  // One arena would hand back everything but costs 15 % more daemon CPU on small clips (0.58
  // against 0.51 ms a clip over UploadClips, 4 streams): its lock is shared by every thread.
  mallopt(M_ARENA_MAX, 2);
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
  bool insecure_flag = false;
  for (const auto& key : ConfigKeys()) {
    if (key == "insecure") {
      // A plain flag: --insecure (also --insecure=false).
      flag_options[key] = app.add_flag(ConfigFlagName(key), insecure_flag,
                                       "serve on a non-loopback address without TLS and tokens "
                                       "(logged as a warning; env MOTIONDB_INSECURE)");
      continue;
    }
    flag_options[key] = app.add_option(ConfigFlagName(key), flag_values[key],
                                       "setting " + key + " (env " + ConfigEnvName(key) + ")");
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
  if (flag_options["insecure"]->count() > 0)
    sources.flags["insecure"] = insecure_flag ? "true" : "false";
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
    logger.Flush();
    // A configuration the daemon refuses (listening policy, TLS or tokens files) is bad
    // input: 2, like a bad flag. 1 for the rest (address in use, database).
    const auto code = daemon.status().code();
    return code == motiondb::StatusCode::kFailedPrecondition ||
                   code == motiondb::StatusCode::kInvalidArgument
               ? 2
               : 1;
  }
  logger.Info("listening", {{"address", config->listen},
                            {"port", (*daemon)->port()},
                            {"db", motiondb::DisplayDatabase(config->db)},
                            {"version", MOTIONDB_VERSION},
                            {"max_clip_bytes", config->max_clip_bytes},
                            {"max_message_bytes", config->max_message_bytes},
                            {"max_frames", config->max_frames},
                            {"max_batch_clips", config->max_batch_clips},
                            {"max_batch_bytes", config->max_batch_bytes}});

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
