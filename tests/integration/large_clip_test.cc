// A large clip through the real daemon: UploadClip and Analyze parse and analyze it on
// clip_threads threads (engine/parallel.h), and what is stored and answered is the same, bit
// for bit, as with one thread.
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

}  // namespace
}  // namespace motiondb::testing
