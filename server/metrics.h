// Prometheus metrics of one motiondbd: call counts by method and gRPC code, latency histograms
// by method, and gauges read at scrape time (clips, database size, uptime, build info).
// Rendered in the Prometheus text exposition format, version 0.0.4
// (https://prometheus.io/docs/instrumenting/exposition_formats/). Owned by the Daemon (no
// globals); thread-safe: ObserveCall and Render may run concurrently from any thread.
//
// Exposed series (all names prefixed motiondb_):
//   requests_total{method,code}            counter, one per finished call
//   request_errors_total{method,code}      counter, calls whose code is not OK
//   request_duration_seconds{method}       histogram (buckets kLatencyBuckets, seconds)
//   clips, frames, skeletons                gauges from the repository at scrape time
//   database_size_bytes                     gauge, the SQLite main file (page_count * page_size)
//   uptime_seconds                          gauge, since the Metrics object was created
//   build_info{version}                     gauge, always 1
//   scrape_errors_total                     counter, scrapes whose repository read failed
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>

#include "engine/status.h"

namespace motiondb::server {

// Upper bounds of the latency histogram buckets, seconds (+Inf is implied).
inline constexpr std::array<double, 14> kLatencyBuckets = {
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};

// What the gauges read at scrape time.
struct LibraryGauges {
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  std::int64_t skeletons = 0;
  std::int64_t database_bytes = 0;
};

class Metrics {
 public:
  // version goes into build_info; read_gauges is called once per Render (it may fail: the
  // gauges are then left out and scrape_errors_total counts it).
  Metrics(std::string version, std::function<Result<LibraryGauges>()> read_gauges);
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // One finished call: method ("GetClip"), gRPC code name ("OK", "NOT_FOUND"), latency in
  // seconds (negative is counted as 0).
  void ObserveCall(std::string_view method, std::string_view code, double seconds);

  // The whole exposition, "# HELP"/"# TYPE" lines included, series sorted by label values.
  std::string Render();

 private:
  struct Histogram {
    std::array<std::uint64_t, kLatencyBuckets.size()> buckets{};  // not cumulative
    std::uint64_t count = 0;
    double sum = 0;
  };

  const std::string version_;
  const std::function<Result<LibraryGauges>()> read_gauges_;
  const std::chrono::steady_clock::time_point started_;

  std::mutex mu_;                                                       // guards everything below
  std::map<std::pair<std::string, std::string>, std::uint64_t> calls_;  // (method, code)
  std::map<std::string, Histogram> latency_;                            // by method
  std::uint64_t scrape_errors_ = 0;
};

// A label value escaped for the text format (backslash, double quote, newline).
std::string EscapeLabelValue(std::string_view v);

}  // namespace motiondb::server
