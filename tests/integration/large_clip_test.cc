// A large clip through the real daemon: UploadClip and Analyze parse and analyze it on
// clip_threads threads (engine/parallel.h), and what is stored and answered is the same, bit
// for bit, as with one thread. A large upload written to a spool file as it arrives
// (upload_spool_min_bytes, storage/source_spool.h) is stored and answered as one held in
// memory, over every upload call, and leaves no spool file behind, also when its stream is cut.
#include <cstdio>
#include <set>
#include <thread>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

// A corpus clip's rows played again and again, to `frames` frames: past two pieces of the
// engine's parallel passes (1 MiB of rows, 2,048 frames).
std::string Long(const std::string& text, int frames) {
  const std::size_t rows_at = text.find('\n', text.find("Frame Time:")) + 1;
  const std::string rows = text.substr(rows_at);
  const int per_copy = static_cast<int>(std::count(rows.begin(), rows.end(), '\n'));
  std::string out = text.substr(0, rows_at);
  int have = 0;
  while (have + per_copy <= frames) {
    out += rows;
    have += per_copy;
  }
  const std::size_t at = out.find("Frames:");
  out.replace(at, out.find('\n', at) - at, "Frames: " + std::to_string(have));
  return out;
}

std::string StoredSignature(Rpc& rpc, const std::string& id) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(60));
  v1::GetClipRequest req;
  req.set_id(id);
  req.set_include_signature(true);
  v1::GetClipResponse resp;
  const grpc::Status s = rpc.stub().GetClip(&ctx, req, &resp);
  EXPECT_TRUE(s.ok()) << Describe(s);
  return resp.signature().SerializeAsString();
}

std::string AnalyzedSignature(Rpc& rpc, const std::string& text) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(60));
  v1::AnalyzeResponse resp;
  auto writer = rpc.stub().Analyze(&ctx, &resp);
  v1::AnalyzeRequest h;
  h.mutable_header();
  writer->Write(h);
  for (std::size_t at = 0; at < text.size(); at += 1 << 20) {
    v1::AnalyzeRequest c;
    c.set_chunk(text.substr(at, 1 << 20));
    writer->Write(c);
  }
  writer->WritesDone();
  const grpc::Status s = writer->Finish();
  EXPECT_TRUE(s.ok()) << Describe(s);
  return resp.signature().SerializeAsString();
}

TEST(LargeClip, ParallelParseAndAnalysisStoreWhatOneThreadStores) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string text =
      Long(ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"), 9000);
  ASSERT_GT(text.size(), 4u << 20);
  std::string stored[2], analyzed[2];
  for (int threads : {1, 4}) {
    TempDir dir("large_clip_" + std::to_string(threads));
    Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
    ASSERT_TRUE(d.Start({"--clip-threads", std::to_string(threads)}));
    Rpc rpc(d.address());
    v1::UploadClipResponse uploaded;
    const grpc::Status up = rpc.Upload("long.bvh", text, &uploaded);
    ASSERT_TRUE(up.ok()) << Describe(up);
    stored[threads > 1] = StoredSignature(rpc, uploaded.id());
    analyzed[threads > 1] = AnalyzedSignature(rpc, text);
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_FALSE(stored[0].empty());
  EXPECT_EQ(stored[0], stored[1]) << "the stored signature depends on clip_threads";
  ASSERT_FALSE(analyzed[0].empty());
  EXPECT_EQ(analyzed[0], analyzed[1]) << "Analyze's signature depends on clip_threads";
}

// One UploadClips call of (name, bytes) clips, each in 1 MiB chunks; the answers' ids in order
// ("" for a clip refused).
std::vector<std::string> UploadBatch(
    Rpc& rpc, const std::vector<std::pair<std::string, std::string>>& clips) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(120));
  auto stream = rpc.stub().UploadClips(&ctx);
  std::vector<std::string> ids(clips.size());
  std::thread reader([&] {
    v1::UploadClipsResponse r;
    while (stream->Read(&r)) {
      EXPECT_FALSE(r.has_error()) << r.name() << ": " << r.error().message();
      if (r.index() >= 0 && r.index() < static_cast<int>(ids.size())) ids[r.index()] = r.id();
    }
  });
  bool open = true;
  for (const auto& [name, bytes] : clips) {
    v1::UploadClipsRequest header;
    header.mutable_header()->set_name(name);
    header.mutable_header()->set_size_bytes(static_cast<std::int64_t>(bytes.size()));
    open = open && stream->Write(header);
    for (std::size_t at = 0; open && at < bytes.size(); at += 1 << 20) {
      v1::UploadClipsRequest chunk;
      chunk.set_chunk(bytes.substr(at, 1 << 20));
      open = stream->Write(chunk);
    }
  }
  stream->WritesDone();
  reader.join();
  const grpc::Status s = stream->Finish();
  EXPECT_TRUE(s.ok()) << Describe(s);
  return ids;
}

// What an upload in progress spools, and what it may leave: the spool folder's files, the spools
// in a SQLite library's `.sources` folder, and the daemon's open spools (a nameless one shows as
// "... (deleted)" among its file descriptors).
std::vector<std::string> SpoolLeftovers(const Daemon& d, const fs::path& spool_dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(spool_dir)) out.push_back(e.path().string());
  if (!d.on_postgres()) {
    for (const std::string& name : SourceFileNames(d.db())) {
      if (name.rfind("spool-", 0) == 0) out.push_back(name);
    }
  }
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(d.pid()) + "/fd", ec)) {
    const std::string target = fs::read_symlink(e.path(), ec).string();
    if (target.find("/spool-") != std::string::npos) out.push_back("open: " + target);
  }
  return out;
}

TEST(LargeClip, ASpooledUploadIsStoredAndAnsweredAsAHeldOne) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string base =
      ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh");
  const std::string declared = LargeClip(base, 3u << 20, 1);    // UploadClip, size said
  const std::string undeclared = LargeClip(base, 3u << 20, 2);  // UploadClip, size not said
  const std::string batch_a = LargeClip(base, 2u << 20, 3), batch_b = LargeClip(base, 5u << 20, 4);
  const std::string small = BvhVariant(base, 5);
  const std::vector<std::string> all = {declared, undeclared, batch_a, small, batch_b};
  std::vector<std::string> answers[2];  // [spooled]: the stored signatures, then Analyze's
  for (bool spooled : {false, true}) {
    SCOPED_TRACE(spooled ? "spooled" : "held");
    TempDir dir(spooled ? "spooled_upload" : "held_upload");
    const fs::path spool_dir = dir.path() / "spool";
    fs::create_directories(spool_dir);
    Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
    ASSERT_TRUE(d.Start({"--upload-spool-min-bytes", spooled ? "1048576" : "0",
                         "--upload-spool-dir", spool_dir.string()}));
    Rpc rpc(d.address());
    std::vector<std::string> ids(2);
    v1::UploadClipResponse r;
    grpc::Status s = rpc.Upload("declared.bvh", declared, &r, std::chrono::seconds(60), 1 << 20,
                                static_cast<std::int64_t>(declared.size()));
    ASSERT_TRUE(s.ok()) << Describe(s);
    ids[0] = r.id();
    s = rpc.Upload("undeclared.bvh", undeclared, &r);
    ASSERT_TRUE(s.ok()) << Describe(s);
    ids[1] = r.id();
    const std::vector<std::string> batch =
        UploadBatch(rpc, {{"a.bvh", batch_a}, {"small.bvh", small}, {"b.bvh", batch_b}});
    ASSERT_EQ(batch.size(), 3u);
    ids.insert(ids.end(), batch.begin(), batch.end());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      ASSERT_FALSE(ids[i].empty()) << i;
      std::string got;
      ASSERT_TRUE(rpc.Download(ids[i], &got).ok());
      EXPECT_TRUE(got == all[i]) << "download " << i << " differs from its upload";
      answers[spooled].push_back(StoredSignature(rpc, ids[i]));
    }
    answers[spooled].push_back(AnalyzedSignature(rpc, batch_b));
    if (!d.on_postgres()) {
      // On SQLite each large source is its file: renamed from its spool, not copied.
      std::set<std::string> files = SourceFileNames(d.db());
      for (int i : {0, 1, 2, 4}) EXPECT_EQ(files.count(ids[i]), 1u) << i;
    }
    EXPECT_EQ(SpoolLeftovers(d, spool_dir), std::vector<std::string>{});
    EXPECT_EQ(d.Stop(), 0);
  }
  ASSERT_EQ(answers[0].size(), 6u);
  for (std::size_t i = 0; i < answers[0].size(); ++i) {
    EXPECT_FALSE(answers[0][i].empty());
    EXPECT_EQ(answers[0][i], answers[1][i]) << "answer " << i << " differs when spooled";
  }
}

// The point of the spool: a clip the daemon does not hold. Its peak over the upload stays far
// below the clip's own size (text 160 MB, binary motion ~185 MB; held, it took both at once;
// spooled, 25-60 MB over the start whatever the size, docs/security.md).
TEST(LargeClip, ASpooledUploadsMemoryDoesNotGrowWithTheClip) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string text =
      LargeClip(ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"),
                160u << 20, 1);
  TempDir dir("spooled_memory");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  Rpc rpc(d.address());
  if (!ResetPeakRss(d.pid())) GTEST_SKIP() << "cannot reset the daemon's VmHWM here";
  const long before = RssKib(d.pid());
  v1::UploadClipResponse r;
  const grpc::Status s = rpc.Upload("large.bvh", text, &r, std::chrono::seconds(120), 1 << 20,
                                    static_cast<std::int64_t>(text.size()));
  ASSERT_TRUE(s.ok()) << Describe(s);
  const long peak = RssKib(d.pid(), "VmHWM");
  std::printf("[ measured ] spooled upload of %zu MB: daemon VmRSS %ld MB before, peak %ld MB\n",
              text.size() >> 20, before >> 10, peak >> 10);
  EXPECT_LT(peak - before, static_cast<long>(text.size() >> 10) / 2)
      << "KiB over the start, for a clip of " << (text.size() >> 10) << " KiB";
  EXPECT_EQ(d.Stop(), 0);
}

TEST(LargeClip, ACutSpooledUploadLeavesNoSpoolFile) {
  MOTIONDB_REQUIRE_CORPUS();
  const std::string text = LargeClip(
      ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh"), 4u << 20, 1);
  TempDir dir("cut_spooled_upload");
  const fs::path spool_dir = dir.path() / "spool";
  fs::create_directories(spool_dir);
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(
      d.Start({"--upload-spool-min-bytes", "1048576", "--upload-spool-dir", spool_dir.string()}));
  Rpc rpc(d.address());
  {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::UploadClipResponse r;
    auto writer = rpc.stub().UploadClip(&ctx, &r);
    v1::UploadClipRequest header;
    header.mutable_header()->set_name("cut.bvh");
    header.mutable_header()->set_size_bytes(static_cast<std::int64_t>(text.size()));
    ASSERT_TRUE(writer->Write(header));
    for (std::size_t at = 0; at < text.size() / 2; at += 1 << 20) {
      v1::UploadClipRequest chunk;
      chunk.set_chunk(text.substr(at, 1 << 20));
      ASSERT_TRUE(writer->Write(chunk));
    }
    // The server has the first half in its spool by now, or soon: wait for the file.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (SpoolLeftovers(d, spool_dir).empty() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_FALSE(SpoolLeftovers(d, spool_dir).empty()) << "the upload was not spooled";
    ctx.TryCancel();
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!SpoolLeftovers(d, spool_dir).empty() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(SpoolLeftovers(d, spool_dir), std::vector<std::string>{});
  EXPECT_EQ(rpc.ClipCount(), 0);
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
