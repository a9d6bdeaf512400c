// Issue #5 "Crashes and restarts": parallel clients upload hundreds of clips (corpus files and
// distinct one-value variants of them) while motiondbd is killed with SIGKILL at spread-out
// moments; after each restart on the same library (on SQLite the database then passes PRAGMA
// integrity_check and foreign_key_check) every acknowledged upload downloads byte-identical, and
// every stored clip is whole (source, motion, signature, major group, skeleton) and is one of
// the clips sent. On a PostgreSQL run (MOTIONDB_TEST_POSTGRES) the same, read through psql.
// Also SIGTERM with slow uploads and downloads in flight: they finish and the daemon exits 0
// within its grace; past the grace it still exits 0 in bounded time and stores no prefix.
#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <unordered_map>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Corpus files small enough that a round is a few seconds (every file up to 300 KiB: most of
// the corpus).
std::vector<std::string> SmallCorpusTexts() {
  std::vector<std::string> out;
  for (const fs::path& p : CorpusFiles()) {
    if (fs::file_size(p) <= 300 * 1024) out.push_back(ReadFile(p));
  }
  return out;
}

// Every clips row has all its parts, and no part is left without its clip (a source file, codec
// 2, is checked against the folder: SourceFileNames).
const char* kOrphanSql = R"sql(
SELECT 'clip missing a part', count(*) FROM clips c WHERE
  NOT EXISTS (SELECT 1 FROM clip_sources s WHERE s.clip_id = c.id AND (s.codec IN (1, 2) OR length(s.bytes) = c.byte_size))
  OR NOT EXISTS (SELECT 1 FROM signatures g WHERE g.clip_id = c.id AND g.settings = c.signature_settings)
  OR NOT EXISTS (SELECT 1 FROM clip_major j WHERE j.clip_id = c.id AND j.settings = c.signature_settings)
  OR NOT EXISTS (SELECT 1 FROM skeletons k WHERE k.id = c.skeleton_id);
SELECT 'source without clip', count(*) FROM clip_sources WHERE clip_id NOT IN (SELECT id FROM clips);
SELECT 'motion without clip', count(*) FROM clip_motion WHERE clip_id NOT IN (SELECT id FROM clips);
SELECT 'signature without clip', count(*) FROM signatures WHERE clip_id NOT IN (SELECT id FROM clips);
SELECT 'major without clip', count(*) FROM clip_major WHERE clip_id NOT IN (SELECT id FROM clips);
SELECT 'features without clip', count(*) FROM signature_features WHERE clip_id NOT IN (SELECT id FROM clips);
SELECT 'tags without clip', count(*) FROM clip_tags WHERE clip_id NOT IN (SELECT id FROM clips);
)sql";
const char* kOrphanExpected =
    "clip missing a part|0\nsource without clip|0\nmotion without clip|0\n"
    "signature without clip|0\nmajor without clip|0\nfeatures without clip|0\n"
    "tags without clip|0\n";

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto nl = text.find('\n', start);
    out.push_back(text.substr(start, nl - start));
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return out;
}

// With a few clips of 1.5 MB among them each round, whose sources are files beside a SQLite
// library: after every kill each stored one has its file and no file is left without a clip.
TEST(CrashRestart, SigkillDuringParallelUploadsLosesNothingAcknowledged) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::vector<std::string> texts = SmallCorpusTexts();
  ASSERT_GE(texts.size(), 80u);
  TempDir dir("crash");
  const fs::path db = dir.path() / "db.sqlite";
  Daemon d(db, dir.path() / "daemon.log");
  if (!d.on_postgres() && !HaveSqliteShell()) {
    MOTIONDB_SKIP_MISSING("the sqlite3 shell (Debian package sqlite3) is missing");
  }
  // The library is read beside the daemon with the backend's own shell (sqlite3 or psql).
  auto query = [&](const std::string& sql) {
    return d.on_postgres() ? PsqlQuery(d.db(), sql, dir.path()) : SqliteQuery(db, sql, dir.path());
  };
  ASSERT_TRUE(d.Start());

  constexpr int kClients = 4;
  // Acknowledged uploads before the kill, per round; the last round is not killed. A little
  // jitter (printed) moves the kill off the acknowledgement itself.
  const std::vector<int> kill_after = {3, 25, 60, 110, -1};
  std::map<std::string, std::string> acked;                // id -> bytes the server confirmed
  std::unordered_map<std::size_t, std::vector<int>> sent;  // hash of bytes -> payload keys
  std::vector<std::string> payloads;                       // every payload ever sent
  int total_acked = 0;

  for (std::size_t round = 0; round < kill_after.size(); ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    // This round's payloads: one variant of each file (round 0 the files themselves).
    const std::size_t first = payloads.size();
    for (std::size_t i = 0; i < texts.size(); ++i) {
      payloads.push_back(round == 0 ? texts[i] : BvhVariant(texts[i], static_cast<int>(round)));
      if (i % 16 == 5) {
        payloads.push_back(LargeClip(texts[i], 3u << 19, 100 * static_cast<int>(round + 1)));
      }
    }
    for (std::size_t k = first; k < payloads.size(); ++k) {
      sent[std::hash<std::string>{}(payloads[k])].push_back(static_cast<int>(k));
    }
    std::atomic<std::size_t> next{first};
    std::atomic<int> round_acked{0};
    std::atomic<bool> killed{false};
    std::mutex mu;
    std::vector<std::string> failures;  // errors before the kill
    std::vector<std::pair<std::string, int>> round_ids;
    Rpc rpc(d.address());
    std::vector<std::thread> clients;
    const auto t0 = Clock::now();
    for (int c = 0; c < kClients; ++c) {
      clients.emplace_back([&] {
        for (;;) {
          const std::size_t i = next.fetch_add(1);
          if (i >= payloads.size()) return;
          v1::UploadClipResponse r;
          const grpc::Status s = rpc.Upload("clip_" + std::to_string(i) + ".bvh", payloads[i], &r,
                                            std::chrono::seconds(60), 64 << 10);
          std::lock_guard lock(mu);
          if (s.ok()) {
            round_ids.emplace_back(r.id(), static_cast<int>(i));
            ++round_acked;
          } else {
            if (!killed) failures.push_back(Describe(s));
            return;  // the daemon is gone (or broken): stop this client
          }
        }
      });
    }
    if (kill_after[round] >= 0) {
      while (round_acked < kill_after[round] && next < payloads.size()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      const int jitter_ms = static_cast<int>((round * 37) % 23);
      std::this_thread::sleep_for(std::chrono::milliseconds(jitter_ms));
      {
        std::lock_guard lock(mu);
        killed = true;
      }
      EXPECT_EQ(d.Stop(SIGKILL), -1);
      std::printf(
          "[ measured ] round %zu: SIGKILL at %.3f s after %d acknowledged uploads "
          "(+%d ms)\n",
          round, Seconds(t0), kill_after[round], jitter_ms);
    }
    for (auto& t : clients) t.join();
    EXPECT_TRUE(failures.empty()) << "upload failed while the daemon was up: " << failures[0];
    for (const auto& [id, i] : round_ids) acked[id] = payloads[i];
    total_acked += round_acked;
    std::printf("[ measured ] round %zu: %d uploads acknowledged in %.2f s (%d clients)\n", round,
                round_acked.load(), Seconds(t0), kClients);

    // Restart on the same file, then check it with the sqlite3 shell beside the daemon.
    if (kill_after[round] >= 0) {
      ASSERT_TRUE(d.Start());
    }
    if (!d.on_postgres()) {
      // The file's own checks are SQLite's; PostgreSQL enforces its foreign keys itself and
      // recovers from a client's SIGKILL by rolling back, with no file here to check. On both,
      // every clip is whole (kOrphanSql) and every acknowledged one byte-identical (below).
      EXPECT_EQ(SqliteQuery(db, "PRAGMA integrity_check;", dir.path()), "ok\n");
      EXPECT_EQ(SqliteQuery(db, "PRAGMA foreign_key_check;", dir.path()), "");
      const std::vector<std::string> with_files = Lines(SqliteQuery(
          db, "SELECT clip_id FROM clip_sources WHERE codec = 2 ORDER BY 1;", dir.path()));
      if (round + 1 == kill_after.size()) {
        EXPECT_FALSE(with_files.empty());
      }
      EXPECT_EQ(SourceFileNames(db), std::set<std::string>(with_files.begin(), with_files.end()));
    }
    EXPECT_EQ(query(kOrphanSql), kOrphanExpected);
    const std::vector<std::string> stored = Lines(query("SELECT id FROM clips ORDER BY id;"));
    Rpc after(d.address());
    EXPECT_EQ(after.ClipCount(), static_cast<long long>(stored.size()));
    // Every acknowledged upload is there, byte for byte.
    int checked = 0;
    for (const auto& [id, bytes] : acked) {
      std::string back;
      const grpc::Status s = after.Download(id, &back);
      ASSERT_TRUE(s.ok()) << "acknowledged clip " << id << " lost: " << Describe(s);
      ASSERT_TRUE(back == bytes) << "acknowledged clip " << id << " differs after the restart";
      ++checked;
    }
    // Every stored clip is one that was sent (a commit whose acknowledgement the kill ate is
    // allowed, and it must be whole, which kOrphanSql checked).
    int unacked = 0;
    for (const std::string& id : stored) {
      if (acked.count(id)) continue;
      ++unacked;
      std::string back;
      ASSERT_TRUE(after.Download(id, &back).ok()) << id;
      bool known = false;
      for (int k : sent[std::hash<std::string>{}(back)]) known = known || payloads[k] == back;
      EXPECT_TRUE(known) << "stored clip " << id << " is none of the clips sent";
    }
    EXPECT_EQ(stored.size(), acked.size() + unacked);
    std::printf(
        "[ measured ] round %zu after restart: integrity ok, %d acknowledged clips "
        "byte-identical, %d stored without acknowledgement (whole)\n",
        round, checked, unacked);
  }
  EXPECT_GE(total_acked, 200);
  EXPECT_EQ(d.Stop(), 0);
}

// Uploads in chunks with a pause after each: a slow client.
grpc::Status SlowUpload(Rpc& rpc, const std::string& name, const std::string& bytes,
                        std::size_t chunk, std::chrono::milliseconds pause,
                        std::atomic<int>* chunks_sent, v1::UploadClipResponse* out) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(120));
  auto writer = rpc.stub().UploadClip(&ctx, out);
  v1::UploadClipRequest header;
  header.mutable_header()->set_name(name);
  bool open = writer->Write(header);
  for (std::size_t at = 0; open && at < bytes.size(); at += chunk) {
    v1::UploadClipRequest m;
    m.set_chunk(bytes.substr(at, chunk));
    open = writer->Write(m);
    ++*chunks_sent;
    std::this_thread::sleep_for(pause);
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST(CrashRestart, SigtermLetsSlowUploadsAndDownloadsFinishAndExitsZero) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string base =
      ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_bow_active_001.bvh");
  TempDir dir("sigterm");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--shutdown-grace-seconds", "20"}));
  Rpc rpc(d.address());
  const std::string big = LargeClip(base, 8u << 20, 1000);
  v1::UploadClipResponse stored;
  ASSERT_TRUE(rpc.Upload("big.bvh", big, &stored).ok());

  constexpr int kUploads = 3, kDownloads = 2;
  std::vector<std::string> up_bytes;
  for (int i = 0; i < kUploads; ++i) up_bytes.push_back(LargeClip(base, 4u << 20, 2000 + i));
  std::vector<grpc::Status> up_status(kUploads), down_status(kDownloads);
  std::vector<v1::UploadClipResponse> up_resp(kUploads);
  std::vector<std::string> down_bytes(kDownloads);
  std::atomic<int> chunks{0}, messages{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kUploads; ++i) {
    threads.emplace_back([&, i] {
      // 4 MB in 64 KB chunks, 25 ms apart: about 1.6 s per upload.
      up_status[i] = SlowUpload(rpc, "slow_" + std::to_string(i) + ".bvh", up_bytes[i], 64 << 10,
                                std::chrono::milliseconds(25), &chunks, &up_resp[i]);
    });
  }
  for (int i = 0; i < kDownloads; ++i) {
    threads.emplace_back([&, i] {
      // 8 MB in 128 KB messages read 20 ms apart: flow control holds the server's writes.
      grpc::ClientContext ctx;
      Rpc::SetTimeout(ctx, std::chrono::seconds(120));
      v1::DownloadClipRequest req;
      req.set_id(stored.id());
      req.set_chunk_bytes(128 << 10);
      auto reader = rpc.stub().DownloadClip(&ctx, req);
      v1::DownloadClipResponse msg;
      while (reader->Read(&msg)) {
        down_bytes[i] += msg.chunk();
        ++messages;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      down_status[i] = reader->Finish();
    });
  }
  // Every call is under way: some chunks sent and some messages received.
  const auto wait_until = Clock::now() + std::chrono::seconds(20);
  while ((chunks < 3 * kUploads || messages < 3 * kDownloads) && Clock::now() < wait_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto t0 = Clock::now();
  const int code = d.Stop(SIGTERM);
  const double stop_s = Seconds(t0);
  for (auto& t : threads) t.join();
  EXPECT_EQ(code, 0) << d.LogText();
  EXPECT_LT(stop_s, 20.0 + 2.0) << "exit past the grace bound";
  for (int i = 0; i < kUploads; ++i) {
    EXPECT_TRUE(up_status[i].ok()) << "upload " << i << ": " << Describe(up_status[i]);
    EXPECT_TRUE(up_resp[i].created());
  }
  for (int i = 0; i < kDownloads; ++i) {
    EXPECT_TRUE(down_status[i].ok()) << "download " << i << ": " << Describe(down_status[i]);
    EXPECT_TRUE(down_bytes[i] == big) << "download " << i << " incomplete";
  }
  std::printf(
      "[ measured ] SIGTERM with %d slow uploads and %d slow downloads in flight: all "
      "finished, exit %d after %.2f s\n",
      kUploads, kDownloads, code, stop_s);

  // The finished uploads are durable: restart and read them back.
  ASSERT_TRUE(d.Start({"--shutdown-grace-seconds", "1"}));
  Rpc again(d.address());
  for (int i = 0; i < kUploads; ++i) {
    std::string back;
    ASSERT_TRUE(again.Download(up_resp[i].id(), &back).ok());
    EXPECT_TRUE(back == up_bytes[i]);
  }
  EXPECT_EQ(again.ClipCount(), 1 + kUploads);

  // Past the grace: a 1 s grace and an upload that would take about 5 s. The daemon exits 0 in
  // bounded time, the upload fails, and no prefix of it is stored.
  std::atomic<int> slow_chunks{0};
  grpc::Status cut;
  v1::UploadClipResponse cut_resp;
  const std::string slow = LargeClip(base, 4u << 20, 3000);
  std::thread slow_client([&] {
    cut = SlowUpload(again, "too_slow.bvh", slow, 32 << 10, std::chrono::milliseconds(40),
                     &slow_chunks, &cut_resp);
  });
  while (slow_chunks < 5) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto t1 = Clock::now();
  const int code2 = d.Stop(SIGTERM);
  const double stop2_s = Seconds(t1);
  slow_client.join();
  EXPECT_EQ(code2, 0) << d.LogText();
  EXPECT_LT(stop2_s, 1.0 + 2.0);
  EXPECT_FALSE(cut.ok());
  std::printf(
      "[ measured ] SIGTERM with an upload longer than the 1 s grace: exit %d after "
      "%.2f s, the upload got %s\n",
      code2, stop2_s, Describe(cut).c_str());
  ASSERT_TRUE(d.Start());
  Rpc last(d.address());
  EXPECT_EQ(last.ClipCount(), 1 + kUploads) << "a cut-off upload was stored";
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
