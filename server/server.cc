#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "server/tls.h"
#include "storage/open_repository.h"
#include "storage/sqlite/sqlite_repository.h"

namespace motiondb::server {

namespace {
constexpr const char* kServiceName = "motiondb.v1.MotionDb";
}

Result<std::unique_ptr<Daemon>> Daemon::Start(const ServerConfig& config, Log& log) {
  // Security settings first: a refused configuration opens nothing (README "Security").
  MOTIONDB_RETURN_IF_ERROR(CheckListenPolicy(config));
  if (!config.web_listen.empty()) {
    ServerConfig web = config;
    web.listen = config.web_listen;
    if (Status policy = CheckListenPolicy(web); !policy.ok()) {
      return FailedPrecondition("web_listen: " + policy.message());
    }
  }
  auto credentials = MakeServerCredentials(config);
  if (!credentials.ok()) return credentials.status();
  std::unique_ptr<Authorizer> authorizer = std::make_unique<Authorizer>();
  if (!config.tokens_file.empty()) {
    auto tokens = TokenTable::Load(config.tokens_file);
    if (!tokens.ok()) return tokens.status();
    authorizer = std::make_unique<Authorizer>(std::move(tokens).value());
  }
  if (const std::string warning = InsecureListenWarning(config); !warning.empty()) {
    log.Warn("insecure", {{"address", config.listen}, {"warning", warning}});
  }

  // --db: a postgresql:// URI or a SQLite file (storage/open_repository.h); errors hide passwords.
  auto repo = OpenRepository(config.db, {config.sqlite_synchronous, config.reader_connections});
  if (!repo.ok()) return repo.status();

  std::unique_ptr<Daemon> d(new Daemon());
  d->repo_ = std::move(repo).value();
  ServiceLimits limits;
  limits.max_message_bytes = config.max_message_bytes;
  limits.max_clip_bytes = config.max_clip_bytes;
  limits.max_frames = config.max_frames;
  limits.max_batch_clips = config.max_batch_clips;
  limits.max_batch_bytes = config.max_batch_bytes;
  limits.upload_threads = config.upload_threads;
  limits.clip_threads = config.clip_threads;
  limits.max_values = config.max_values;
  limits.upload_idle_timeout = std::chrono::seconds(config.upload_idle_timeout_seconds);
  limits.max_upload_memory_bytes = config.max_upload_memory_bytes;
  limits.spool_min_bytes = config.upload_spool_min_bytes;
  limits.spool_dir = config.upload_spool_dir;
  search::SearchOptions search;
  search.min_clips = config.ann_min_clips;
  search.ann.keep_answers = config.ann_clip_store;
  search.poll_ms = config.index_poll_ms;
  search.save_seconds = config.index_save_seconds;
  search.stale_seconds = config.replica_stale_seconds;
  if (!config.index_dir.empty()) {
    // Before the service: its index loads from this folder at once.
    auto dir = search::IndexDir::Open(config.index_dir);
    if (!dir.ok()) return dir.status();
    d->index_dir_.emplace(std::move(dir).value());
    search.index_dir = d->index_dir_->path();
    search.replica = d->index_dir_->replica();
  }
  // A spool folder the daemon cannot write shows at the first large upload (UNAVAILABLE) or
  // as long clips' tracks kept in memory: said at start instead.
  if (config.upload_spool_min_bytes > 0 && ::access(config.upload_spool_dir.c_str(), W_OK) != 0) {
    log.Warn("upload_spool_dir_unwritable",
             {{"path", config.upload_spool_dir},
              {"warning", std::string("large uploads that do not spool into a SQLite library's "
                                      ".sources folder will fail: ") +
                              std::strerror(errno)}});
  }
  d->service_ = std::make_unique<MotionDbService>(*d->repo_, log, limits, search);
  d->authorizer_ = std::move(authorizer);
  d->service_->set_authorizer(d->authorizer_.get());
  if (!config.metrics_listen.empty()) {
    Repository* repo = d->repo_.get();
    d->metrics_ = std::make_unique<Metrics>(MOTIONDB_VERSION, [repo]() -> Result<LibraryGauges> {
      auto stats = repo->GetStats();
      if (!stats.ok()) return stats.status();
      return LibraryGauges{stats->clips, stats->total_frames, stats->skeletons,
                           stats->database_bytes};
    });
    d->service_->set_metrics(d->metrics_.get());
    auto http = MetricsHttpServer::Start(config.metrics_listen, *d->metrics_);
    if (!http.ok()) return http.status();
    d->metrics_http_ = std::move(http).value();
    const std::string& mhost = d->metrics_http_->host();
    const std::string metrics_address =
        (mhost.find(':') != std::string::npos ? "[" + mhost + "]" : mhost) + ":" +
        std::to_string(d->metrics_http_->port());
    log.Info("metrics_listening", {{"address", metrics_address}, {"path", "/metrics"}});
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  // Plaintext unless TLS is configured; CheckListenPolicy above keeps plaintext on loopback
  // unless insecure was asked for.
  builder.AddListeningPort(config.listen, *credentials, &d->port_);
  builder.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(config.max_message_bytes));
  builder.RegisterService(d->service_.get());
  d->server_ = builder.BuildAndStart();
  if (!d->server_ || d->port_ == 0) {
    return Unavailable("cannot listen on " + config.listen);
  }
  if (auto* health = d->server_->GetHealthCheckService()) {
    health->SetServingStatus(kServiceName, true);
  }
  if (!config.web_listen.empty()) {
    // The viewer calls the service in process: the same handlers, token checks and call log.
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(static_cast<int>(config.max_message_bytes));
    args.SetMaxSendMessageSize(static_cast<int>(config.max_message_bytes));
    auto web = WebHttpServer::Start(config, d->server_->InProcessChannel(args));
    if (!web.ok()) return web.status();
    d->web_http_ = std::move(web).value();
    const std::string& whost = d->web_http_->host();
    log.Info("web_listening",
             {{"address", (whost.find(':') != std::string::npos ? "[" + whost + "]" : whost) + ":" +
                              std::to_string(d->web_http_->port())},
              {"web_port", d->web_http_->port()},
              {"tls", TlsEnabled(config)},
              {"root", d->web_http_->root()}});
  }
  log.Info("security", {{"tls", TlsEnabled(config)},
                        {"mutual_tls", TlsEnabled(config) && !config.tls_client_ca.empty()},
                        {"tokens", d->authorizer_->token_count()},
                        {"token_checks", d->authorizer_->enabled()}});
  return d;
}

void Daemon::Shutdown(std::chrono::system_clock::time_point deadline) {
  web_http_.reset();  // its calls go through server_
  if (server_) {
    if (auto* health = server_->GetHealthCheckService()) health->SetServingStatus(false);
    server_->Shutdown(deadline);
    server_->Wait();
    server_.reset();
  }
  metrics_http_.reset();  // before the repository it reads
  service_.reset();
  repo_.reset();  // closes the database after the last call has finished
}

Daemon::~Daemon() { Shutdown(std::chrono::system_clock::now()); }

}  // namespace motiondb::server
