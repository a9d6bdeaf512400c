// UploadClips (the batch upload RPC, issue #6) through a real motiondbd on loopback, on this
// run's backend (SQLite, or PostgreSQL with MOTIONDB_TEST_POSTGRES): real corpus files stored
// in one call and byte-identical on download; a bad file in the middle reported with its
// line and column and nothing of it stored; duplicates; the per-clip size cap and the group
// bound; cancel and SIGKILL in the middle of a batch leave only whole, answered-or-not clips.
#include <atomic>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "storage/repository.h"
#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

struct Item {
  std::string name;
  std::string bytes;
};

// The tables a clip has rows in; each count must move by exactly the stored clips.
const char* kCountSql =
    "SELECT (SELECT count(*) FROM clips), (SELECT count(*) FROM clip_sources), "
    "(SELECT count(*) FROM signatures), "
    "(SELECT count(*) FROM clip_major), (SELECT count(*) FROM signature_features), "
    "(SELECT count(*) FROM clip_tags);";

// Every clip row with all its parts, and no part without its clip.
const char* kWholeSql =
    "SELECT count(*) FROM clips c WHERE NOT EXISTS (SELECT 1 FROM clip_sources s WHERE "
    "s.clip_id = c.id AND (s.codec = 1 OR length(s.bytes) = c.byte_size)) OR NOT EXISTS "
    "(SELECT 1 FROM signatures g WHERE "
    "g.clip_id = c.id) OR NOT EXISTS (SELECT 1 FROM skeletons k WHERE k.id = c.skeleton_id);\n"
    "SELECT (SELECT count(*) FROM clip_sources WHERE clip_id NOT IN (SELECT id FROM clips)) + "
    "(SELECT count(*) FROM signatures WHERE clip_id NOT IN (SELECT id FROM clips));";

class BatchUpload : public ::testing::Test {
 protected:
  bool Start(std::vector<std::string> flags = {}) {
    if (!daemon_.Start(flags)) return false;
    rpc_ = std::make_unique<Rpc>(daemon_.address());
    return true;
  }

  // One UploadClips call with every item (chunk_bytes-sized chunks); the answers in arrival
  // order.
  grpc::Status Send(const std::vector<Item>& items, std::vector<v1::UploadClipsResponse>* out,
                    std::size_t chunk_bytes = 1 << 20) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(120));
    auto stream = rpc_->stub().UploadClips(&ctx);
    std::thread reader([&] {
      v1::UploadClipsResponse r;
      while (stream->Read(&r)) out->push_back(r);
    });
    bool open = true;
    for (const Item& item : items) {
      v1::UploadClipsRequest header;
      header.mutable_header()->set_name(item.name);
      open = open && stream->Write(header);
      for (std::size_t at = 0; open && at < item.bytes.size(); at += chunk_bytes) {
        v1::UploadClipsRequest chunk;
        chunk.set_chunk(item.bytes.substr(at, chunk_bytes));
        open = stream->Write(chunk);
      }
    }
    stream->WritesDone();
    reader.join();
    return stream->Finish();
  }

  // Query result text on this run's backend ("" when the SQLite shell is missing).
  std::string Query(const std::string& sql) {
    if (daemon_.on_postgres()) return PsqlQuery(daemon_.db(), sql, dir_.path());
    if (!HaveSqliteShell()) return "";
    return SqliteQuery(dir_.path() / "db.sqlite", sql, dir_.path());
  }

  void ExpectDownloads(const std::string& id, const std::string& bytes) {
    std::string got;
    const grpc::Status s = rpc_->Download(id, &got);
    ASSERT_TRUE(s.ok()) << Describe(s);
    EXPECT_TRUE(got == bytes) << "download of " << id << " differs from the upload";
  }

  TempDir dir_{"batch_upload"};
  Daemon daemon_{dir_.path() / "db.sqlite", dir_.path() / "daemon.log"};
  std::unique_ptr<Rpc> rpc_;
};

// Up to `count` corpus files of at most max_bytes, in corpus order; with distinct = true no
// two with the same bytes (the corpus holds a few identical copies).
std::vector<Item> SmallCorpus(std::size_t max_bytes, std::size_t count, bool distinct = true) {
  std::vector<Item> out;
  std::set<std::string> seen;
  for (const fs::path& p : CorpusFiles()) {
    if (out.size() == count) break;
    if (fs::file_size(p) > max_bytes) continue;
    std::string bytes = ReadFile(p);
    if (distinct && !seen.insert(bytes).second) continue;
    out.push_back({p.filename().string(), std::move(bytes)});
  }
  return out;
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

TEST_F(BatchUpload, CorpusFilesAreStoredInGroupsAndDownloadByteIdentical) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--max-batch-clips", "7"}));
  // Every corpus file up to 1 MB, in 256 KiB chunks (clips of several chunks among them).
  std::vector<Item> items = SmallCorpus(1 << 20, 1000, /*distinct=*/false);
  ASSERT_GE(items.size(), 40u);
  std::vector<v1::UploadClipsResponse> answers;
  const grpc::Status s = Send(items, &answers, 256 << 10);
  ASSERT_TRUE(s.ok()) << Describe(s);
  ASSERT_EQ(answers.size(), items.size());
  std::set<std::string> ids;
  for (std::size_t i = 0; i < items.size(); ++i) {
    SCOPED_TRACE(items[i].name);
    const v1::UploadClipsResponse& a = answers[i];
    EXPECT_EQ(a.index(), static_cast<int>(i));
    EXPECT_EQ(a.name(), items[i].name);
    ASSERT_FALSE(a.has_error()) << a.error().message();
    EXPECT_EQ(a.id().size(), 64u);
    EXPECT_EQ(a.clip().id(), a.id());
    EXPECT_EQ(a.clip().name(), items[i].name);
    EXPECT_EQ(a.clip().size_bytes(), static_cast<std::int64_t>(items[i].bytes.size()));
    EXPECT_GT(a.clip().frames(), 0);
    if (ids.insert(a.id()).second) {
      EXPECT_TRUE(a.created());
      ExpectDownloads(a.id(), items[i].bytes);
    } else {
      EXPECT_FALSE(a.created());  // the corpus holds byte-identical copies
    }
  }
  EXPECT_EQ(rpc_->ClipCount(), static_cast<long long>(ids.size()));
  std::printf("[ measured ] %zu corpus files in one UploadClips call, groups of 7\n", items.size());
}

TEST_F(BatchUpload, ABadFileInTheMiddleIsReportedAndNothingOfItIsStored) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start());
  std::vector<Item> good = SmallCorpus(200 << 10, 4);
  ASSERT_EQ(good.size(), 4u);
  const std::string before = Query(kCountSql);
  std::vector<Item> items = {
      good[0],
      good[1],
      {"truncated_in_offset.bvh", ReadFile(TestDataDir() / "bad" / "truncated_in_offset.bvh")},
      {"", good[3].bytes},  // a bad name
      {"empty.bvh", ""},    // no bytes at all
      good[2]};
  std::vector<v1::UploadClipsResponse> answers;
  const grpc::Status s = Send(items, &answers);
  ASSERT_TRUE(s.ok()) << Describe(s);
  ASSERT_EQ(answers.size(), 6u);
  for (int i : {0, 1, 5}) {
    EXPECT_FALSE(answers[i].has_error()) << i << ": " << answers[i].error().message();
    EXPECT_TRUE(answers[i].created());
    ExpectDownloads(answers[i].id(), items[i].bytes);
  }
  EXPECT_EQ(answers[2].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(answers[2].error().message(),
            "8:13: expected a number for the OFFSET's z, found end of input");
  EXPECT_TRUE(answers[2].id().empty());
  EXPECT_FALSE(answers[2].has_clip());
  EXPECT_EQ(answers[3].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(answers[4].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_NE(answers[4].error().message().find("no clip bytes"), std::string::npos);
  EXPECT_EQ(rpc_->ClipCount(), 3);
  // Exactly three clips' rows in every table, and every clip whole.
  if (const std::string after = Query(kCountSql); !after.empty()) {
    EXPECT_EQ(before, daemon_.on_postgres() ? before : "0|0|0|0|0|0\n");
    EXPECT_EQ(after.substr(0, 6), "3|3|3|");
    EXPECT_EQ(Query(kWholeSql), "0\n0\n");
  }
}

// A large clip's source is written to a file while the clip is parsed and analyzed; a clip that
// is then not stored (bad late in its motion, or named as another) leaves no file behind.
TEST_F(BatchUpload, ALargeClipNotStoredLeavesNoSourceFile) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start());
  const fs::path large = CorpusDir() / "large";
  const std::string a = ReadFile(large / "cmu_01_01_fairmotion_120fps.bvh");
  const std::string b = ReadFile(large / "dataset-1_dance-short_normal_001.bvh");
  ASSERT_GE(b.size(), kStagedSourceMinBytes);
  // The last value of the last row is no number.
  std::string bad = b;
  const std::size_t last = bad.find_last_of("0123456789");
  bad.replace(last, 1, "x");
  std::vector<v1::UploadClipsResponse> first;
  ASSERT_TRUE(Send({{"a", a}}, &first).ok());
  ASSERT_EQ(first.size(), 1u);
  ASSERT_FALSE(first[0].has_error()) << first[0].error().message();
  std::vector<v1::UploadClipsResponse> answers;
  const grpc::Status s = Send({{"bad", bad},
                               {"a", BvhVariant(a, 1)},  // named as the stored clip
                               {"c", BvhVariant(b, 1)},
                               {"c", BvhVariant(b, 2)}},  // named as an earlier clip of the call
                              &answers);
  ASSERT_TRUE(s.ok()) << Describe(s);
  ASSERT_EQ(answers.size(), 4u);
  EXPECT_EQ(answers[0].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(answers[1].error().code(), static_cast<int>(grpc::StatusCode::ALREADY_EXISTS));
  EXPECT_FALSE(answers[2].has_error()) << answers[2].error().message();
  EXPECT_EQ(answers[3].error().code(), static_cast<int>(grpc::StatusCode::ALREADY_EXISTS));
  EXPECT_EQ(rpc_->ClipCount(), 2);
  ExpectDownloads(answers[2].id(), BvhVariant(b, 1));
  if (!daemon_.on_postgres()) {
    // One file each for the two stored clips, no spool.
    const std::set<std::string> files = SourceFileNames(daemon_.db());
    EXPECT_EQ(files.size(), 2u);
    for (const std::string& f : files) EXPECT_EQ(f.rfind("spool-", 0), std::string::npos) << f;
  }
}

TEST_F(BatchUpload, DuplicatesInTheCallAndInTheLibrary) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--max-batch-clips", "2"}));
  std::vector<Item> good = SmallCorpus(200 << 10, 3);
  v1::UploadClipResponse stored;
  ASSERT_TRUE(rpc_->Upload("already.bvh", good[2].bytes, &stored).ok());
  // A and its copy in the same group, and again in a later group; C already stored.
  std::vector<Item> items = {good[0],
                             {"copy-of-a", good[0].bytes},
                             good[1],
                             {"copy-of-c", good[2].bytes},
                             {"late-copy-of-a", good[0].bytes}};
  std::vector<v1::UploadClipsResponse> answers;
  ASSERT_TRUE(Send(items, &answers).ok());
  ASSERT_EQ(answers.size(), 5u);
  for (const auto& a : answers) ASSERT_FALSE(a.has_error()) << a.error().message();
  EXPECT_TRUE(answers[0].created());
  EXPECT_FALSE(answers[1].created());
  EXPECT_EQ(answers[1].id(), answers[0].id());
  EXPECT_EQ(answers[1].clip().name(), good[0].name);  // the first copy is kept
  EXPECT_TRUE(answers[2].created());
  EXPECT_FALSE(answers[3].created());
  EXPECT_EQ(answers[3].id(), stored.id());
  EXPECT_EQ(answers[3].clip().name(), "already.bvh");
  EXPECT_FALSE(answers[4].created());
  EXPECT_EQ(answers[4].id(), answers[0].id());
  EXPECT_EQ(rpc_->ClipCount(), 3);
}

TEST_F(BatchUpload, ATooLargeClipFailsAloneAndGroupsAreAnsweredBeforeTheStreamEnds) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--max-batch-clips", "2", "--max-clip-bytes", "200000"}));
  std::vector<Item> good = SmallCorpus(150 << 10, 3);
  ASSERT_EQ(good.size(), 3u);
  std::string big = ReadFile(CorpusFiles().front());
  for (const fs::path& p : CorpusFiles()) {
    if (fs::file_size(p) > 300 << 10) big = ReadFile(p);
  }
  ASSERT_GT(big.size(), 200000u);
  std::vector<v1::UploadClipsResponse> answers;
  const grpc::Status s = Send({good[0], {"big.bvh", big}, good[1], good[2]}, &answers, 64 << 10);
  ASSERT_TRUE(s.ok()) << Describe(s);
  ASSERT_EQ(answers.size(), 4u);
  EXPECT_EQ(answers[1].error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  EXPECT_NE(answers[1].error().message().find("max_clip_bytes"), std::string::npos);
  for (int i : {0, 2, 3}) EXPECT_FALSE(answers[i].has_error()) << answers[i].error().message();
  EXPECT_EQ(rpc_->ClipCount(), 3);

  // A full group (2 clips) is answered while the stream is still open, as soon as the next
  // clip's header shows the second one complete: the server holds at most one group, it does
  // not wait for the whole call.
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(60));
  auto stream = rpc_->stub().UploadClips(&ctx);
  for (int k = 1; k <= 3; ++k) {
    v1::UploadClipsRequest m;
    m.mutable_header()->set_name("open-" + std::to_string(k));
    ASSERT_TRUE(stream->Write(m));
    m.set_chunk(BvhVariant(good[0].bytes, k));
    ASSERT_TRUE(stream->Write(m));
  }
  v1::UploadClipsResponse r;
  ASSERT_TRUE(stream->Read(&r));
  EXPECT_EQ(r.index(), 0);
  ASSERT_TRUE(stream->Read(&r));
  EXPECT_EQ(r.index(), 1);
  EXPECT_TRUE(r.created());
  EXPECT_EQ(rpc_->ClipCount(), 5);  // committed before the answer; the third is not yet
  stream->WritesDone();
  ASSERT_TRUE(stream->Read(&r));
  EXPECT_EQ(r.index(), 2);
  EXPECT_FALSE(stream->Read(&r));
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(rpc_->ClipCount(), 6);
}

TEST_F(BatchUpload, CancelMidBatchStoresNothingOfTheOpenGroup) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--max-batch-clips", "3"}));
  std::vector<Item> good = SmallCorpus(200 << 10, 1);
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(60));
  auto stream = rpc_->stub().UploadClips(&ctx);
  auto send = [&](int k, bool whole) {
    const std::string text = BvhVariant(good[0].bytes, k);
    v1::UploadClipsRequest m;
    m.mutable_header()->set_name("c" + std::to_string(k));
    ASSERT_TRUE(stream->Write(m));
    m.set_chunk(whole ? text : text.substr(0, text.size() / 2));
    ASSERT_TRUE(stream->Write(m));
  };
  // One whole group, answered (so stored) once clip 4's header closes it; then clip 4, 5
  // whole and half of clip 6.
  for (int k = 1; k <= 4; ++k) send(k, true);
  v1::UploadClipsResponse r;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(stream->Read(&r));
  send(5, true);
  send(6, false);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the server has read them
  ctx.TryCancel();
  EXPECT_FALSE(stream->Read(&r));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The daemon has finished with the call once it logs it.
  for (int i = 0; i < 200 && daemon_.LogText().find("UploadClips") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(rpc_->ClipCount(), 3);
  for (int k = 1; k <= 3; ++k) {
    v1::UploadClipResponse again;
    ASSERT_TRUE(rpc_->Upload("again", BvhVariant(good[0].bytes, k), &again).ok());
    EXPECT_FALSE(again.created()) << k;
  }
  if (!Query(kWholeSql).empty()) {
    EXPECT_EQ(Query(kWholeSql), "0\n0\n");
  }
}

TEST_F(BatchUpload, SigkillDuringABatchKeepsEveryAnsweredClipAndOnlyWholeOnes) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--max-batch-clips", "8"}));
  std::vector<Item> good = SmallCorpus(100 << 10, 1);
  std::map<std::string, std::string> sent;  // name -> bytes
  std::vector<v1::UploadClipsResponse> answers;
  std::mutex mu;
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(60));
  auto stream = rpc_->stub().UploadClips(&ctx);
  std::thread reader([&] {
    v1::UploadClipsResponse r;
    while (stream->Read(&r)) {
      std::lock_guard lock(mu);
      answers.push_back(r);
      if (answers.size() == 20) ::kill(daemon_.pid(), SIGKILL);  // mid-call, between groups
    }
  });
  for (int k = 1; k <= 400; ++k) {
    const std::string name = "k" + std::to_string(k);
    const std::string text = BvhVariant(good[0].bytes, k);
    sent[name] = text;
    v1::UploadClipsRequest m;
    m.mutable_header()->set_name(name);
    if (!stream->Write(m)) break;
    m.set_chunk(text);
    if (!stream->Write(m)) break;
  }
  stream->WritesDone();
  reader.join();
  EXPECT_FALSE(stream->Finish().ok());
  daemon_.Stop(SIGKILL);
  ASSERT_TRUE(Start());
  ASSERT_GE(answers.size(), 20u);
  // Every answered clip is stored, byte-identical; every stored clip is one that was sent.
  for (const auto& a : answers) {
    ASSERT_FALSE(a.has_error()) << a.error().message();
    ExpectDownloads(a.id(), sent.at(a.name()));
  }
  const long long stored = rpc_->ClipCount();
  EXPECT_GE(stored, static_cast<long long>(answers.size()));
  EXPECT_LE(stored, static_cast<long long>(sent.size()));
  EXPECT_EQ(stored % 8, 0) << "a group is stored whole or not at all";
  if (const std::string whole = Query(kWholeSql); !whole.empty()) {
    EXPECT_EQ(whole, "0\n0\n");
  }
  std::printf("[ measured ] SIGKILL after %zu answers: %lld clips stored of %zu sent\n",
              answers.size(), stored, sent.size());
}

TEST_F(BatchUpload, CliUploadsAFolderInBatches) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start());
  const fs::path folder = dir_.path() / "in";
  fs::create_directories(folder);
  std::vector<Item> good = SmallCorpus(200 << 10, 1);
  for (int k = 1; k <= 5; ++k) {
    WriteFile(folder / ("f" + std::to_string(k) + ".bvh"), BvhVariant(good[0].bytes, k));
  }
  WriteFile(folder / "zz_bad.bvh", ReadFile(TestDataDir() / "bad" / "truncated_in_offset.bvh"));
  const CliResult r =
      RunCli(daemon_.address(), {"--json", "upload", folder.string(), "--batch", "2"}, dir_.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  int created = 0, errors = 0;
  std::size_t start = 0;
  while (start < r.out.size()) {
    const auto nl = r.out.find('\n', start);
    const std::string line = r.out.substr(start, nl - start);
    start = nl == std::string::npos ? r.out.size() : nl + 1;
    if (line.find("\"status\":\"created\"") != std::string::npos) ++created;
    if (line.find("\"status\":\"error\"") != std::string::npos) {
      ++errors;
      EXPECT_NE(line.find("8:13"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(created, 5) << r.out;
  EXPECT_EQ(errors, 1) << r.out;
  EXPECT_EQ(rpc_->ClipCount(), 5);
}

// The server dies in the middle of `motiondb upload --batch`: every file still gets a record
// (path, status, and an error for each one not stored) and the text summary adds up.
// A folder of large clips goes in calls of at most 32 MiB of files past each call's first (so
// that the jobs share it out to its end), not in calls of --batch files alone.
TEST_F(BatchUpload, CliCapsACallOfLargeFilesInBytes) {
  MOTIONDB_REQUIRE_CORPUS();
  ASSERT_TRUE(Start({"--log-format", "json"}));
  const fs::path folder = dir_.path() / "large";
  fs::create_directories(folder);
  for (int k = 1; k <= 6; ++k) {
    for (const fs::path& p : CorpusFiles("large")) {
      const fs::path to = folder / ("f" + std::to_string(k) + "_" + p.filename().string());
      WriteFile(to, BvhVariant(ReadFile(p), k));
    }
  }
  // In file-name order, as the CLI sends them.
  std::vector<fs::path> names;
  for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path());
  std::sort(names.begin(), names.end());
  std::size_t want_calls = 0;
  std::uintmax_t call = 0, total = 0;
  for (const fs::path& p : names) {
    const std::uintmax_t n = fs::file_size(p);
    if (want_calls == 0 || call + n > (std::uintmax_t{32} << 20)) {
      ++want_calls;
      call = 0;
    }
    call += n;
    total += n;
  }
  ASSERT_GT(total, std::uintmax_t{40} << 20);
  ASSERT_GE(want_calls, 2u);
  const CliResult r = RunCli(daemon_.address(), {"upload", folder.string()}, dir_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(names.size()) + " files: " + std::to_string(names.size()) +
                       " created"),
            std::string::npos)
      << r.out;
  std::size_t calls = 0;
  std::istringstream log(daemon_.LogText());
  for (std::string line; std::getline(log, line);) {
    if (line.find("\"event\":\"call\"") != std::string::npos &&
        line.find("\"method\":\"UploadClips\"") != std::string::npos) {
      ++calls;
    }
  }
  EXPECT_EQ(calls, want_calls);
}

TEST_F(BatchUpload, CliReportsEveryFileWhenTheServerDiesMidBatch) {
  MOTIONDB_REQUIRE_CORPUS();
  std::vector<Item> good = SmallCorpus(100 << 10, 1);
  ASSERT_FALSE(good.empty());
  constexpr int kFiles = 600;
  for (bool json : {true, false}) {
    ASSERT_TRUE(Start({"--max-batch-clips", "4"}));
    const fs::path folder = dir_.path() / (json ? "json_in" : "text_in");
    fs::create_directories(folder);
    for (int k = 1; k <= kFiles; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "f%04d.bvh", k);
      WriteFile(folder / name, BvhVariant(good[0].bytes, (json ? 0 : kFiles) + k));
    }
    const long long before = rpc_->ClipCount();
    std::atomic<bool> killed{false};
    std::thread killer([&] {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (std::chrono::steady_clock::now() < deadline) {
        if (rpc_->ClipCount() >= before + 8) {
          ::kill(daemon_.pid(), SIGKILL);
          killed = true;
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
    std::vector<std::string> args = {"upload", folder.string(), "--batch", "16", "--jobs", "2"};
    if (json) args.insert(args.begin(), "--json");
    const CliResult r = RunCli(daemon_.address(), args, dir_.path());
    killer.join();
    ASSERT_TRUE(killed) << "the upload finished before the daemon could be killed";
    EXPECT_EQ(r.exit_code, 1) << r.err;
    if (json) {
      int lines = 0, created = 0, errors = 0;
      std::istringstream in(r.out);
      std::string line;
      while (std::getline(in, line)) {
        if (line.empty()) continue;
        ++lines;
        EXPECT_EQ(line.find("\"path\":\"\""), std::string::npos) << line;
        const bool error = line.find("\"status\":\"error\"") != std::string::npos;
        const bool ok = line.find("\"status\":\"created\"") != std::string::npos ||
                        line.find("\"status\":\"exists\"") != std::string::npos;
        EXPECT_TRUE(error != ok) << line;
        if (error) {
          ++errors;
          EXPECT_EQ(line.find("\"error\":\"\""), std::string::npos) << line;
        } else {
          ++created;
          EXPECT_EQ(line.find("\"id\":\"\""), std::string::npos) << line;
        }
      }
      EXPECT_EQ(lines, kFiles) << r.out.substr(0, 2000);
      EXPECT_GT(errors, 0);
      std::printf("[ measured ] server killed mid-batch: %d records (%d stored, %d errors)\n",
                  lines, created, errors);
    } else {
      std::smatch m;
      ASSERT_TRUE(std::regex_search(
          r.out, m,
          std::regex("(\\d+) files: (\\d+) created, (\\d+) already stored, (\\d+) failed")))
          << r.out;
      EXPECT_EQ(std::stoi(m[1]), kFiles);
      EXPECT_EQ(std::stoi(m[2]) + std::stoi(m[3]) + std::stoi(m[4]), kFiles) << m[0];
      EXPECT_GT(std::stoi(m[4]), 0);
    }
    daemon_.Stop(SIGKILL);
  }
}

}  // namespace
}  // namespace motiondb::testing
