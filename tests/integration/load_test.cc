// Issue #5 "Load": 64 concurrent clients on loopback for a fixed time (20 s; set
// MOTIONDB_LOAD_SECONDS for a longer run) mixing UploadClip, FindSimilar, Blend and
// DownloadClip against one motiondbd. Every call must succeed; latency p50/p99 per method and
// the daemon's VmRSS at start, after warm-up (the first quarter) and at the end are printed,
// and the growth after warm-up is bounded (generously: it is there to catch leaks, not noise).
#include <atomic>
#include <map>
#include <mutex>
#include <random>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

using Clock = std::chrono::steady_clock;

int LoadSeconds() {
  const char* env = std::getenv("MOTIONDB_LOAD_SECONDS");
  const int s = env ? std::atoi(env) : 0;
  return s > 0 ? s : 20;
}

TEST(Load, SixtyFourClientsMixedCallsAllSucceedAndMemoryStaysFlat) {
  MOTIONDB_REQUIRE_CORPUS();
  const int seconds = LoadSeconds();
  constexpr int kClients = 64;
  TempDir dir("load");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  Rpc setup(d.address());

  // The library to query: 30 Bandai clips (22 joints, 30 fps, one skeleton family).
  std::vector<std::string> texts;
  for (const fs::path& p : CorpusFiles("labelled/bandai-namco-1")) {
    if (texts.size() == 30) break;
    if (fs::file_size(p) <= 250 * 1024) texts.push_back(ReadFile(p));
  }
  ASSERT_EQ(texts.size(), 30u);
  std::vector<std::string> ids;
  std::vector<int> frames;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    v1::UploadClipResponse r;
    ASSERT_TRUE(setup.Upload("lib_" + std::to_string(i) + ".bvh", texts[i], &r).ok());
    ids.push_back(r.id());
    frames.push_back(r.clip().frames());
  }
  // Uploads during the run draw from 30 files x 8 variants: new clips arrive early in the
  // run, repeats (created = false) later, so the library's growth levels off.
  constexpr int kVariants = 8;
  std::vector<std::string> upload_pool;
  for (int v = 1; v <= kVariants; ++v) {
    for (const std::string& t : texts) upload_pool.push_back(BvhVariant(t, v));
  }

  const pid_t pid = d.pid();
  const long rss_start = RssKib(pid);
  enum Method { kUpload, kSimilar, kBlend, kDownload, kMethods };
  const char* names[kMethods] = {"UploadClip", "FindSimilar", "Blend", "DownloadClip"};
  std::mutex mu;
  std::vector<double> latency[kMethods];
  std::map<std::string, int> failures;  // "Method: CODE: message" -> count
  std::atomic<long long> calls{0};
  const auto start = Clock::now();
  const auto end = start + std::chrono::seconds(seconds);

  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      Rpc rpc(d.address());  // a channel per client, as separate processes would have
      std::mt19937 rng(1234 + c);
      std::vector<double> mine[kMethods];
      std::map<std::string, int> my_failures;
      while (Clock::now() < end) {
        const int pick = static_cast<int>(rng() % 100);
        const Method m = pick < 20   ? kUpload
                         : pick < 50 ? kSimilar
                         : pick < 70 ? kBlend
                                     : kDownload;
        const std::size_t a = rng() % ids.size();
        const auto t0 = Clock::now();
        grpc::Status s;
        switch (m) {
          case kUpload: {
            // One name per distinct clip: names are unique, the same bytes may come again.
            const std::size_t k = rng() % upload_pool.size();
            s = rpc.Upload("load_" + std::to_string(k) + ".bvh", upload_pool[k]);
          } break;
          case kSimilar: {
            grpc::ClientContext ctx;
            Rpc::SetTimeout(ctx, std::chrono::seconds(60));
            v1::FindSimilarRequest req;
            req.set_clip_id(ids[a]);
            v1::FindSimilarResponse resp;
            s = rpc.stub().FindSimilar(&ctx, req, &resp);
            if (s.ok() && resp.results_size() != 10) {
              s = grpc::Status(grpc::StatusCode::INTERNAL, "expected 10 results");
            }
            break;
          }
          case kBlend: {
            // A clip spliced onto itself: always one skeleton and frame time.
            grpc::ClientContext ctx;
            Rpc::SetTimeout(ctx, std::chrono::seconds(60));
            v1::BlendRequest req;
            req.set_clip_a_id(ids[a]);
            req.set_clip_b_id(ids[a]);
            req.set_cut_a(frames[a] / 2);
            req.set_cut_b(frames[a] / 4);
            req.set_before(5);
            req.set_after(5);
            v1::BlendResponse resp;
            s = rpc.stub().Blend(&ctx, req, &resp);
            if (s.ok() && resp.bvh().empty()) {
              s = grpc::Status(grpc::StatusCode::INTERNAL, "empty blend");
            }
            break;
          }
          default: {
            std::string bytes;
            s = rpc.Download(ids[a], &bytes);
            if (s.ok() && bytes != texts[a]) {
              s = grpc::Status(grpc::StatusCode::DATA_LOSS, "download differs");
            }
            break;
          }
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        mine[m].push_back(ms);
        ++calls;
        if (!s.ok()) ++my_failures[std::string(names[m]) + ": " + Describe(s).substr(0, 160)];
      }
      std::lock_guard lock(mu);
      for (int k = 0; k < kMethods; ++k) {
        latency[k].insert(latency[k].end(), mine[k].begin(), mine[k].end());
      }
      for (const auto& [k, n] : my_failures) failures[k] += n;
    });
  }
  // RSS after warm-up: the first quarter of the run (caches filled, library mostly grown).
  std::this_thread::sleep_until(start + std::chrono::milliseconds(seconds * 250));
  const long rss_warm = RssKib(pid);
  const long long calls_warm = calls;
  for (auto& t : clients) t.join();
  const double run_s = std::chrono::duration<double>(Clock::now() - start).count();
  const long rss_end = RssKib(pid);

  std::printf("[ measured ] load: %d clients, %.1f s, %lld calls (%.0f calls/s)\n", kClients, run_s,
              calls.load(), calls.load() / run_s);
  for (int k = 0; k < kMethods; ++k) {
    std::printf("[ measured ] %-12s calls %6zu  p50 %8.1f ms  p99 %8.1f ms  max %8.1f ms\n",
                names[k], latency[k].size(), Percentile(latency[k], 0.5),
                Percentile(latency[k], 0.99), Percentile(latency[k], 1.0));
  }
  std::printf(
      "[ measured ] daemon VmRSS: start %ld KiB, after warm-up (%lld calls) %ld KiB, "
      "end %ld KiB\n",
      rss_start, calls_warm, rss_warm, rss_end);
  std::printf("[ measured ] library at the end: %lld clips\n", setup.ClipCount());
  for (const auto& [what, n] : failures) ADD_FAILURE() << n << " x " << what;
  EXPECT_TRUE(failures.empty());
  for (int k = 0; k < kMethods; ++k) EXPECT_GT(latency[k].size(), 10u) << names[k];
  ASSERT_GT(rss_warm, 0);
  ASSERT_GT(rss_end, 0);
  // A leak of even 20 KB per call would pass this bound only on a very short run; the bound is
  // wide because 64 concurrent calls' buffers (blends of 100+ KB, 1 MiB upload chunks) come and
  // go and the allocator keeps some of them.
  EXPECT_LT(rss_end - rss_warm, 96 * 1024 + rss_warm / 2)
      << "daemon memory grew after warm-up: " << rss_warm << " -> " << rss_end << " KiB";
  EXPECT_TRUE(d.Serving());
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
