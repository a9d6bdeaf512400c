// motiondb-bench similar: FindSimilar latency under load, next to the health check's on the
// same connection (BENCHMARKS.md "Similarity at scale").
//
//   motiondb-bench similar [--concurrency C] [--seconds T] [--limit N] [--ids K]
//                         [--order verdict-first|distance] [--warmup S] [--json]
//
// Collects up to K stored clip ids (ListClips, first pages), then C worker threads share ONE
// gRPC channel for T seconds; each loops: FindSimilar by a random one of those ids, then a
// grpc.health.v1 Check. Prints, for each of the two calls: count, errors, throughput (calls
// per second) and latency p50 / p90 / p99 / max in milliseconds; --json as one object. The
// first S seconds are a warm-up and are not counted.
// Exit codes: 0 no call failed, 1 some calls failed (or no stored clips), 2 bad flags.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <random>
#include <thread>

#include "benchmarks/load/load_commands.h"
#include "client/rpc_client.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace motiondb::cli {
namespace {

struct BenchArgs {
  int concurrency = 2;
  double seconds = 10;
  double warmup = 1;
  int limit = 10;
  int ids = 2000;
  std::string order = "verdict-first";
};

struct Samples {
  std::vector<double> ms;
  long long errors = 0;
  std::string first_error;
};

double Percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

nlohmann::json Summary(Samples& s, double seconds) {
  nlohmann::json j;
  j["count"] = s.ms.size();
  j["errors"] = s.errors;
  j["per_second"] = s.ms.size() / seconds;
  j["p50_ms"] = Percentile(s.ms, 0.50);
  j["p90_ms"] = Percentile(s.ms, 0.90);
  j["p99_ms"] = Percentile(s.ms, 0.99);
  j["max_ms"] = s.ms.empty() ? 0.0 : *std::max_element(s.ms.begin(), s.ms.end());
  if (!s.first_error.empty()) j["first_error"] = s.first_error;
  return j;
}

void Authorize(grpc::ClientContext& ctx, const std::string& token) {
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
}

int RunBench(const BenchArgs& args, const GlobalOptions& global) {
  if (args.concurrency < 1 || args.concurrency > 256) {
    return ReportUsageError("--concurrency must be 1..256");
  }
  if (!(args.seconds > 0) || args.warmup < 0) {
    return ReportUsageError("--seconds must be > 0 and --warmup >= 0");
  }
  if (args.limit < 1 || args.limit > 1000) return ReportUsageError("--limit must be 1..1000");
  if (args.ids < 1) return ReportUsageError("--ids must be >= 1");
  v1::SimilarOrder order;
  if (args.order == "verdict-first") {
    order = v1::SIMILAR_ORDER_VERDICT_FIRST;
  } else if (args.order == "distance") {
    order = v1::SIMILAR_ORDER_DISTANCE;
  } else {
    return ReportUsageError("--order must be verdict-first or distance");
  }
  std::shared_ptr<grpc::ChannelCredentials> creds;
  std::string error;
  if (!MakeChannelCredentials(global, &creds, &error)) return ReportUsageError(error);
  grpc::ChannelArguments channel_args;
  channel_args.SetMaxReceiveMessageSize(-1);
  // One connection for every worker and both calls (no per-thread subchannels).
  auto channel = grpc::CreateCustomChannel(ServerAddress(global), creds, channel_args);
  auto stub = v1::MotionDb::NewStub(channel);
  auto health = grpc::health::v1::Health::NewStub(channel);
  const std::string token = BearerToken(global);

  std::vector<std::string> ids;
  std::string page_token;
  do {
    auto ctx = MakeContext(std::chrono::seconds(60));
    Authorize(*ctx, token);
    v1::ListClipsRequest req;
    req.set_page_size(1000);
    req.set_page_token(page_token);
    v1::ListClipsResponse resp;
    const grpc::Status st = stub->ListClips(ctx.get(), req, &resp);
    if (!st.ok()) return ReportRpcError(st, global);
    for (const auto& c : resp.clips()) ids.push_back(c.id());
    page_token = resp.next_page_token();
  } while (!page_token.empty() && static_cast<int>(ids.size()) < args.ids);
  if (static_cast<int>(ids.size()) > args.ids) ids.resize(args.ids);
  if (ids.empty()) {
    std::fprintf(stderr, "error: the server stores no clips to query\n");
    return 1;
  }

  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto counted_from = start + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(args.warmup));
  const auto stop = counted_from + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(args.seconds));
  std::mutex mu;
  Samples similar, checks;
  auto worker = [&](int w) {
    std::mt19937_64 rng(1234 + w);
    std::uniform_int_distribution<std::size_t> pick(0, ids.size() - 1);
    Samples my_similar, my_checks;
    auto record = [&](Samples& s, Clock::time_point t0, const grpc::Status& st) {
      const auto t1 = Clock::now();
      if (t0 < counted_from) return;
      if (!st.ok()) {
        if (s.errors++ == 0) s.first_error = DescribeRpcError(st, global);
        return;
      }
      s.ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    };
    while (Clock::now() < stop) {
      {
        grpc::ClientContext ctx;
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
        Authorize(ctx, token);
        v1::FindSimilarRequest req;
        req.set_clip_id(ids[pick(rng)]);
        req.set_limit(args.limit);
        req.set_order(order);
        v1::FindSimilarResponse resp;
        const auto t0 = Clock::now();
        record(my_similar, t0, stub->FindSimilar(&ctx, req, &resp));
      }
      {
        grpc::ClientContext ctx;
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
        Authorize(ctx, token);
        grpc::health::v1::HealthCheckRequest req;
        grpc::health::v1::HealthCheckResponse resp;
        const auto t0 = Clock::now();
        record(my_checks, t0, health->Check(&ctx, req, &resp));
      }
    }
    std::lock_guard lock(mu);
    for (auto [to, from] : {std::pair{&similar, &my_similar}, std::pair{&checks, &my_checks}}) {
      to->ms.insert(to->ms.end(), from->ms.begin(), from->ms.end());
      to->errors += from->errors;
      if (to->first_error.empty()) to->first_error = from->first_error;
    }
  };
  std::vector<std::thread> threads;
  for (int w = 0; w < args.concurrency; ++w) threads.emplace_back(worker, w);
  for (auto& t : threads) t.join();

  nlohmann::json out;
  out["server"] = ServerAddress(global);
  out["concurrency"] = args.concurrency;
  out["seconds"] = args.seconds;
  out["limit"] = args.limit;
  out["order"] = args.order;
  out["distinct_ids"] = ids.size();
  out["find_similar"] = Summary(similar, args.seconds);
  out["health"] = Summary(checks, args.seconds);
  const double hp50 = out["health"]["p50_ms"].get<double>();
  out["p50_ratio"] = hp50 > 0 ? out["find_similar"]["p50_ms"].get<double>() / hp50 : 0.0;
  if (global.json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("%d workers on one connection, %.1f s, %zu distinct ids, limit %d, %s\n",
                args.concurrency, args.seconds, ids.size(), args.limit, args.order.c_str());
    std::vector<std::vector<std::string>> rows;
    for (const char* name : {"find_similar", "health"}) {
      const auto& j = out[name];
      rows.push_back(
          {name, std::to_string(j["count"].get<std::size_t>()),
           std::to_string(j["errors"].get<long long>()),
           FormatDouble(j["per_second"].get<double>(), 1),
           FormatDouble(j["p50_ms"].get<double>(), 3), FormatDouble(j["p90_ms"].get<double>(), 3),
           FormatDouble(j["p99_ms"].get<double>(), 3), FormatDouble(j["max_ms"].get<double>(), 3)});
    }
    std::printf("%s", FormatTable({"call", "count", "errors", "per_s", "p50_ms", "p90_ms", "p99_ms",
                                   "max_ms"},
                                  rows)
                          .c_str());
    std::printf("FindSimilar p50 / health p50 = %.2f\n", out["p50_ratio"].get<double>());
    if (!similar.first_error.empty()) {
      std::fprintf(stderr, "first FindSimilar error: %s\n", similar.first_error.c_str());
    }
  }
  return similar.errors + checks.errors > 0 ? 1 : 0;
}

}  // namespace

void RegisterBenchSimilarCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand(
      "similar", "FindSimilar latency under load next to the health check's (one channel)");
  cmd->add_option("--concurrency,-c", args->concurrency, "Worker threads")->capture_default_str();
  cmd->add_option("--seconds,-t", args->seconds, "Measured seconds")->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "Seconds run before measuring")->capture_default_str();
  cmd->add_option("--limit", args->limit, "Results per FindSimilar")->capture_default_str();
  cmd->add_option("--ids", args->ids, "Stored clip ids to query (from the first list pages)")
      ->capture_default_str();
  cmd->add_option("--order", args->order, "verdict-first or distance")->capture_default_str();
  cmd->callback([args, &global] { global.exit_code = RunBench(*args, global); });
}

}  // namespace motiondb::cli
