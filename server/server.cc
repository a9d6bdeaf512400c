#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include "server/tls.h"
#include "storage/open_repository.h"
#include "storage/sqlite_repository.h"

namespace motiondb::server {

namespace {
constexpr const char* kServiceName = "motiondb.v1.MotionDb";
}

Result<std::unique_ptr<Daemon>> Daemon::Start(const ServerConfig& config, Log& log) {
  // Security settings first: a refused configuration opens nothing (README "Security").
  MOTIONDB_RETURN_IF_ERROR(CheckListenPolicy(config));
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
  search::SearchOptions search;
  search.min_clips = config.ann_min_clips;
  search.ann.keep_answers = config.ann_clip_store;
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
  log.Info("security", {{"tls", TlsEnabled(config)},
                        {"mutual_tls", TlsEnabled(config) && !config.tls_client_ca.empty()},
                        {"tokens", d->authorizer_->token_count()},
                        {"token_checks", d->authorizer_->enabled()}});
  return d;
}

void Daemon::Shutdown(std::chrono::system_clock::time_point deadline) {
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
