#include "server/metrics_http.h"

#include <httplib.h>

#include <charconv>

namespace motiondb::server {

Status SplitHostPort(const std::string& address, std::string* host, int* port) {
  const auto bad = [&](const std::string& why) {
    return InvalidArgument("metrics_listen '" + address + "': " + why +
                           " (expected HOST:PORT, e.g. 127.0.0.1:9464)");
  };
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0) return bad("no host and port");
  std::string h = address.substr(0, colon);
  if (h.front() == '[') {
    if (h.back() != ']' || h.size() < 3) return bad("unclosed '['");
    h = h.substr(1, h.size() - 2);
  }
  const std::string p = address.substr(colon + 1);
  int value = -1;
  const auto [ptr, ec] = std::from_chars(p.data(), p.data() + p.size(), value);
  if (p.empty() || ec != std::errc() || ptr != p.data() + p.size() || value < 0 || value > 65535) {
    return bad("port must be 0..65535");
  }
  *host = h;
  *port = value;
  return Status();
}

Result<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(const std::string& listen,
                                                                    Metrics& metrics) {
  std::string host;
  int port = 0;
  if (Status st = SplitHostPort(listen, &host, &port); !st.ok()) return st;
  std::unique_ptr<MetricsHttpServer> s(new MetricsHttpServer());
  s->http_ = std::make_unique<httplib::Server>();
  s->http_->Get("/metrics", [&metrics](const httplib::Request&, httplib::Response& res) {
    res.set_content(metrics.Render(), "text/plain; version=0.0.4; charset=utf-8");
  });
  if (port == 0) {
    port = s->http_->bind_to_any_port(host);
    if (port <= 0) return Unavailable("metrics_listen: cannot bind " + listen);
  } else if (!s->http_->bind_to_port(host, port)) {
    return Unavailable("metrics_listen: cannot bind " + listen);
  }
  s->host_ = host;
  s->port_ = port;
  httplib::Server* http = s->http_.get();
  s->thread_ = std::thread([http] { http->listen_after_bind(); });
  return s;
}

MetricsHttpServer::~MetricsHttpServer() {
  if (http_) http_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace motiondb::server
