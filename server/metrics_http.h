// The metrics HTTP endpoint: GET /metrics answers Metrics::Render() as
// "text/plain; version=0.0.4" (Prometheus text format); every other path is 404. Served by
// cpp-httplib (Debian libcpp-httplib-dev, header-only) on its own thread pool, so a slow scrape
// never holds a gRPC thread. Plain HTTP: put it on loopback or a private network.
#pragma once

#include <memory>
#include <string>
#include <thread>

#include "engine/status.h"
#include "server/metrics.h"

namespace httplib {
class Server;
}

namespace motiondb::server {

class MetricsHttpServer {
 public:
  // listen is "host:port" ("127.0.0.1:9464", "[::1]:0"; port 0 picks a free one, see port()).
  // kInvalidArgument for a malformed address, kUnavailable when it cannot be bound. metrics
  // must outlive the server.
  static Result<std::unique_ptr<MetricsHttpServer>> Start(const std::string& listen,
                                                          Metrics& metrics);
  // Stops serving and joins the thread.
  ~MetricsHttpServer();
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  int port() const { return port_; }
  const std::string& host() const { return host_; }

 private:
  MetricsHttpServer() = default;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::string host_;
  int port_ = 0;
};

// Splits "host:port" / "[v6]:port"; kInvalidArgument naming the address otherwise.
Status SplitHostPort(const std::string& address, std::string* host, int* port);

}  // namespace motiondb::server
