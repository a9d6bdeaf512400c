#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include "storage/open_repository.h"
#include "storage/sqlite_repository.h"

namespace motiondb::server {

namespace {
constexpr const char* kServiceName = "motiondb.v1.MotionDb";
}

Result<std::unique_ptr<Daemon>> Daemon::Start(const ServerConfig& config, Log& log) {
  // --db: a postgresql:// URI or a SQLite file (storage/open_repository.h); errors hide passwords.
  auto repo = OpenRepository(config.db, {config.sqlite_synchronous, config.reader_connections});
  if (!repo.ok()) return repo.status();

  std::unique_ptr<Daemon> d(new Daemon());
  d->repo_ = std::move(repo).value();
  ServiceLimits limits;
  limits.max_message_bytes = config.max_message_bytes;
  limits.max_clip_bytes = config.max_clip_bytes;
  limits.max_frames = config.max_frames;
  d->service_ = std::make_unique<MotionDbService>(*d->repo_, log, limits);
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
  // Insecure credentials: the daemon listens on loopback by default; put it behind a TLS
  // terminating proxy before exposing it.
  builder.AddListeningPort(config.listen, grpc::InsecureServerCredentials(), &d->port_);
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
