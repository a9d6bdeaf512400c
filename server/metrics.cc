#include "server/metrics.h"

#include <cmath>
#include <cstdio>

namespace motiondb::server {
namespace {

// Prometheus numbers: integers without exponent, others with enough digits to round-trip.
std::string Number(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  if (std::isnan(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Bucket bounds as short decimals ("0.1", not 0.10000000000000001).
std::string Bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

void Header(std::string& out, const char* name, const char* type, const char* help) {
  out += "# HELP ";
  out += name;
  out += ' ';
  out += help;
  out += "\n# TYPE ";
  out += name;
  out += ' ';
  out += type;
  out += '\n';
}

}  // namespace

std::string EscapeLabelValue(std::string_view v) {
  std::string out;
  out.reserve(v.size());
  for (char c : v) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

Metrics::Metrics(std::string version, std::function<Result<LibraryGauges>()> read_gauges)
    : version_(std::move(version)),
      read_gauges_(std::move(read_gauges)),
      started_(std::chrono::steady_clock::now()) {}

void Metrics::ObserveCall(std::string_view method, std::string_view code, double seconds) {
  if (!(seconds > 0)) seconds = 0;  // also catches NaN
  std::size_t bucket = 0;
  while (bucket < kLatencyBuckets.size() && seconds > kLatencyBuckets[bucket]) ++bucket;
  std::lock_guard<std::mutex> lock(mu_);
  ++calls_[{std::string(method), std::string(code)}];
  Histogram& h = latency_[std::string(method)];
  if (bucket < kLatencyBuckets.size()) ++h.buckets[bucket];
  ++h.count;
  h.sum += seconds;
}

std::string Metrics::Render() {
  // The repository read happens outside the lock: it may take a while on a busy database.
  Result<LibraryGauges> gauges =
      read_gauges_ ? read_gauges_() : Result<LibraryGauges>(LibraryGauges{});
  const double uptime =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();

  std::lock_guard<std::mutex> lock(mu_);
  if (!gauges.ok()) ++scrape_errors_;
  std::string out;

  Header(out, "motiondb_requests_total", "counter", "Finished gRPC calls by method and code.");
  for (const auto& [key, n] : calls_) {
    out += "motiondb_requests_total{method=\"" + EscapeLabelValue(key.first) + "\",code=\"" +
           EscapeLabelValue(key.second) + "\"} " + std::to_string(n) + "\n";
  }
  Header(out, "motiondb_request_errors_total", "counter",
         "Finished gRPC calls whose code is not OK, by method and code.");
  for (const auto& [key, n] : calls_) {
    if (key.second == "OK") continue;
    out += "motiondb_request_errors_total{method=\"" + EscapeLabelValue(key.first) + "\",code=\"" +
           EscapeLabelValue(key.second) + "\"} " + std::to_string(n) + "\n";
  }
  Header(out, "motiondb_request_duration_seconds", "histogram",
         "Latency of gRPC calls by method, seconds (from the handler's start to its status).");
  for (const auto& [method, h] : latency_) {
    const std::string m = EscapeLabelValue(method);
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < kLatencyBuckets.size(); ++i) {
      cumulative += h.buckets[i];
      out += "motiondb_request_duration_seconds_bucket{method=\"" + m + "\",le=\"" +
             Bound(kLatencyBuckets[i]) + "\"} " + std::to_string(cumulative) + "\n";
    }
    out += "motiondb_request_duration_seconds_bucket{method=\"" + m + "\",le=\"+Inf\"} " +
           std::to_string(h.count) + "\n";
    out += "motiondb_request_duration_seconds_sum{method=\"" + m + "\"} " + Number(h.sum) + "\n";
    out += "motiondb_request_duration_seconds_count{method=\"" + m + "\"} " +
           std::to_string(h.count) + "\n";
  }
  if (gauges.ok()) {
    Header(out, "motiondb_clips", "gauge", "Clips stored.");
    out += "motiondb_clips " + std::to_string(gauges->clips) + "\n";
    Header(out, "motiondb_frames", "gauge", "Frames over all stored clips.");
    out += "motiondb_frames " + std::to_string(gauges->frames) + "\n";
    Header(out, "motiondb_skeletons", "gauge", "Distinct skeletons stored.");
    out += "motiondb_skeletons " + std::to_string(gauges->skeletons) + "\n";
    Header(out, "motiondb_database_size_bytes", "gauge", "Size of the SQLite database, bytes.");
    out += "motiondb_database_size_bytes " + std::to_string(gauges->database_bytes) + "\n";
  }
  Header(out, "motiondb_scrape_errors_total", "counter",
         "Scrapes whose read of the library gauges failed (the gauges were left out).");
  out += "motiondb_scrape_errors_total " + std::to_string(scrape_errors_) + "\n";
  Header(out, "motiondb_uptime_seconds", "gauge", "Seconds since the daemon started.");
  out += "motiondb_uptime_seconds " + Number(uptime) + "\n";
  Header(out, "motiondb_build_info", "gauge", "Always 1; the version is in the label.");
  out += "motiondb_build_info{version=\"" + EscapeLabelValue(version_) + "\"} 1\n";
  return out;
}

}  // namespace motiondb::server
