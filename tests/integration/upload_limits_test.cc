// Upload caps and timeouts through the real daemon (docs/security.md "Limits", "Timeouts"):
// a clip past max_values is refused at its Frames: line before any row is read, caps that could
// not all be stored are refused at start, the uploads in progress hold at most their budget
// together, and idle upload streams are closed with their memory handed back.
#include <thread>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

// A hierarchy of `joints` joints of 6 channels, Frames: `frames`, and only two rows: the cap
// must refuse it from the header, never from the rows.
std::string Claim(int joints, long long frames) {
  std::string t =
      "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\n"
      "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  for (int j = 1; j < joints; ++j) {
    t += "JOINT J" + std::to_string(j) +
         "\n{\nOFFSET 0 1 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
         "Yrotation\n";
  }
  t += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int j = 0; j < joints; ++j) t += "}\n";
  t += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.0083333\n";
  std::string row;
  for (int c = 0; c < 6 * joints; ++c) row += "0 ";
  row.back() = '\n';
  return t + row + row;
}

TEST(UploadLimits, PastMaxValuesIsRefusedAtTheFramesLine) {
  TempDir dir("upload_limits_values");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  Rpc rpc(d.address());
  // 1,000,000 x 120 = 120M values: its motion blob could not be stored (it once took the daemon
  // to 2.59 GB and then failed with INTERNAL "string or blob too big").
  const std::string text = Claim(20, 1'000'000);
  const grpc::Status s = rpc.Upload("claim.bvh", text);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(s);
  const int frames_line = 5 + 4 * 19 + 4 + 20 + 2;  // header, 19 JOINTs, End Site, braces
  EXPECT_EQ(s.error_message(),
            std::to_string(frames_line) +
                ":9: Frames: 1000000 x 120 channels exceeds the limit of 64000000 values");
  // At the cap's edge the claim is checked against the rows instead.
  const grpc::Status edge = rpc.Upload("edge.bvh", Claim(10, 1'000'000));
  EXPECT_EQ(edge.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << Describe(edge);
  EXPECT_NE(edge.error_message().find("Frames: says 1000000 but the data has 2 rows"),
            std::string::npos);
  EXPECT_EQ(rpc.ClipCount(), 0);
}

TEST(UploadLimits, CapsThatCannotBeStoredAreRefusedAtStart) {
  TempDir dir("upload_limits_start");
  for (const std::vector<std::string>& flags :
       {std::vector<std::string>{"--max-values", "117647057"},
        std::vector<std::string>{"--max-clip-bytes", "1000000001"}}) {
    const std::string cmd = ShellQuote((BinDir() / "motiondbd").string()) +
                            " --listen 127.0.0.1:0 --db " +
                            ShellQuote((dir.path() / "db.sqlite").string()) + " " + flags[0] + " " +
                            flags[1] + " >/dev/null 2>&1 </dev/null";
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << flags[0];
  }
}

// A clip of `joints` x 6 channels and `frames` rows of zeros (a valid BVH: the joints stand
// still), a little over 2 bytes a value.
std::string Rows(int joints, int frames) {
  std::string t = Claim(joints, frames);
  const std::size_t rows_at = t.find('\n', t.find("Frame Time:")) + 1;
  const std::string row = t.substr(rows_at, t.find('\n', rows_at) + 1 - rows_at);
  t.resize(rows_at);
  for (int f = 0; f < frames; ++f) t += row;
  return t;
}

// A stream that sent its header and `mb` chunks of 1 MiB and waits: what a slow client's
// upload holds in the daemon while it is still sending.
struct HeldUpload {
  HeldUpload(Rpc& rpc, int mb) {
    Rpc::SetTimeout(ctx, std::chrono::seconds(60));
    writer = rpc.stub().UploadClip(&ctx, &resp);
    v1::UploadClipRequest h;
    h.mutable_header()->set_name("held");
    writer->Write(h);
    for (int k = 0; k < mb; ++k) {
      v1::UploadClipRequest c;
      c.set_chunk(std::string(1 << 20, 'x'));
      writer->Write(c);
    }
  }
  // Waits for the server to end the call (the client never says WritesDone).
  grpc::Status Finish() {
    finished = true;
    return writer->Finish();
  }
  ~HeldUpload() {
    if (finished) return;
    ctx.TryCancel();
    writer->Finish();
  }
  grpc::ClientContext ctx;
  v1::UploadClipResponse resp;
  std::unique_ptr<grpc::ClientWriter<v1::UploadClipRequest>> writer;
  bool finished = false;
};

// An UploadClip whose header says `size_bytes` and that sends nothing more, its stream left
// open: what the daemon answers then cannot wait for chunks.
grpc::Status HeaderOnly(Rpc& rpc, const std::string& name, std::int64_t size_bytes) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(30));
  v1::UploadClipResponse resp;
  auto writer = rpc.stub().UploadClip(&ctx, &resp);
  v1::UploadClipRequest header;
  header.mutable_header()->set_name(name);
  header.mutable_header()->set_size_bytes(size_bytes);
  EXPECT_TRUE(writer->Write(header));
  return writer->Finish();
}

struct BatchItem {
  std::string name;
  std::string text;
  std::int64_t size_bytes = 0;  // 0 = not said
};

// One UploadClips call of `items`, each in chunks of chunk_bytes; the answers, in order (the
// call itself must end OK).
std::vector<v1::UploadClipsResponse> UploadBatch(Rpc& rpc, const std::vector<BatchItem>& items,
                                                 std::size_t chunk_bytes) {
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(30));
  auto stream = rpc.stub().UploadClips(&ctx);
  for (const BatchItem& item : items) {
    v1::UploadClipsRequest h;
    h.mutable_header()->set_name(item.name);
    h.mutable_header()->set_size_bytes(item.size_bytes);
    EXPECT_TRUE(stream->Write(h));
    for (std::size_t at = 0; at < item.text.size(); at += chunk_bytes) {
      v1::UploadClipsRequest c;
      c.set_chunk(item.text.substr(at, chunk_bytes));
      EXPECT_TRUE(stream->Write(c));
    }
  }
  stream->WritesDone();
  std::vector<v1::UploadClipsResponse> answers;
  for (v1::UploadClipsResponse r; stream->Read(&r);) answers.push_back(r);
  EXPECT_TRUE(stream->Finish().ok());
  return answers;
}

// The uploads in progress hold at most max_upload_memory_bytes together: an upload that would
// take them past it is refused with RESOURCE_EXHAUSTED, as its bytes arrive or at its Frames:
// line (24 bytes a motion value), without being parsed, stored or changing the others; once the
// others are done, the same upload stores.
TEST(UploadLimits, UploadsInProgressHoldAtMostTheirBudgetTogether) {
  TempDir dir("upload_limits_budget");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  // One upload at the caps holds 4 MiB + 24 x 100,000 values = 6.6 MB: the least budget allowed.
  ASSERT_TRUE(d.Start({"--max-clip-bytes", "4194304", "--max-values", "100000",
                       "--max-upload-memory-bytes", "8388608"}));
  Rpc rpc(d.address());
  const std::string still = Rows(15, 1000);  // 90,000 values (2.16 MB charged), 180 KB of text
  ASSERT_LT(still.size(), 200'000u);
  {
    HeldUpload a(rpc, 3), b(rpc, 3);  // 6 MiB held; 2 MiB left
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    // Bytes past the budget: refused as they arrive, before anything reads them (not a BVH).
    const grpc::Status bytes = rpc.Upload("bytes.bvh", std::string(3 << 20, 'x'));
    EXPECT_EQ(bytes.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(bytes);
    EXPECT_NE(bytes.error_message().find("past max_upload_memory_bytes (8 MiB)"), std::string::npos)
        << Describe(bytes);
    // The same bytes said in the header: refused before the first chunk.
    const grpc::Status said = HeaderOnly(rpc, "said.bvh", 3 << 20);
    EXPECT_EQ(said.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(said);
    EXPECT_NE(said.error_message().find("past max_upload_memory_bytes (8 MiB)"), std::string::npos)
        << Describe(said);
    // A small text whose motion would not fit: refused at its Frames: line.
    const grpc::Status motion = rpc.Upload("still.bvh", still);
    EXPECT_EQ(motion.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(motion);
    const int frames_line = 5 + 4 * 14 + 4 + 15 + 2;  // as in Claim
    EXPECT_EQ(motion.error_message().rfind(std::to_string(frames_line) + ":9: the daemon's uploads "
                                                                         "in progress hold 6 MiB",
                                           0),
              0u)
        << Describe(motion);
    // The same in a batch: the clip that does not fit is refused, the one that does is stored.
    const std::vector<v1::UploadClipsResponse> answers =
        UploadBatch(rpc, {{"small", Rows(2, 10)}, {"still-in-batch", still}}, still.size());
    ASSERT_EQ(answers.size(), 2u);
    EXPECT_FALSE(answers[0].has_error()) << answers[0].error().message();
    EXPECT_EQ(answers[1].error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED))
        << answers[1].error().message();
    EXPECT_EQ(rpc.ClipCount(), 1);
  }
  // The held streams are gone and gave their bytes back (once the daemon has seen them
  // cancelled): the clip stores now.
  grpc::Status later = rpc.Upload("still.bvh", still);
  for (int tries = 0; tries < 50 && later.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED;
       ++tries) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    later = rpc.Upload("still.bvh", still);
  }
  EXPECT_TRUE(later.ok()) << Describe(later);
  EXPECT_EQ(rpc.ClipCount(), 2);
  EXPECT_EQ(d.Stop(), 0);
}

// UploadHeader.size_bytes: a clip said to be past max_clip_bytes is refused before its first
// chunk; chunks holding more or fewer bytes than said are INVALID_ARGUMENT and store nothing;
// said rightly, one chunk or many, the clip is stored byte for byte; in a batch a clip with a
// wrong size is refused alone.
TEST(UploadLimits, ADeclaredSizeIsCheckedBeforeTheFirstChunkAndAgainstTheChunks) {
  TempDir dir("upload_limits_declared");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--max-clip-bytes", "1000000"}));
  Rpc rpc(d.address());
  const grpc::Status huge = HeaderOnly(rpc, "huge.bvh", 1'000'001);
  EXPECT_EQ(huge.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(huge);
  EXPECT_EQ(huge.error_message(), "clip larger than the server's max_clip_bytes (1000000 bytes)");
  const std::string a = Rows(2, 10), b = Rows(3, 10);
  const auto n = static_cast<std::int64_t>(a.size());
  const auto sec = std::chrono::seconds(30);
  const grpc::Status fewer = rpc.Upload("a.bvh", a, nullptr, sec, 1 << 20, n + 1);
  EXPECT_EQ(fewer.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << Describe(fewer);
  EXPECT_EQ(fewer.error_message(), "the chunks hold " + std::to_string(n) +
                                       " bytes, not the header's size_bytes (" +
                                       std::to_string(n + 1) + ")");
  const grpc::Status more = rpc.Upload("a.bvh", a, nullptr, sec, 100, n - 1);
  EXPECT_EQ(more.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << Describe(more);
  EXPECT_EQ(more.error_message(), "the chunks hold more than the header's size_bytes (" +
                                      std::to_string(n - 1) + " bytes)");
  const grpc::Status negative = rpc.Upload("a.bvh", a, nullptr, sec, 1 << 20, -1);
  EXPECT_EQ(negative.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << Describe(negative);
  EXPECT_EQ(negative.error_message(), "size_bytes must be >= 0 (0 = not said), got -1");
  EXPECT_EQ(rpc.ClipCount(), 0);

  v1::UploadClipResponse one, many;
  ASSERT_TRUE(rpc.Upload("a.bvh", a, &one, sec, 1 << 20, n).ok());  // one chunk
  ASSERT_TRUE(rpc.Upload("b.bvh", b, &many, sec, 7, static_cast<std::int64_t>(b.size())).ok());
  std::string back;
  ASSERT_TRUE(rpc.Download(one.id(), &back).ok());
  EXPECT_EQ(back, a);
  ASSERT_TRUE(rpc.Download(many.id(), &back).ok());
  EXPECT_EQ(back, b);

  const std::string c = Rows(4, 10), e = Rows(5, 10);
  const auto size = [](const std::string& t) { return static_cast<std::int64_t>(t.size()); };
  const std::vector<v1::UploadClipsResponse> answers = UploadBatch(
      rpc, {{"c.bvh", c, size(c)}, {"wrong.bvh", e, size(e) + 5}, {"e.bvh", e, size(e)}}, 1000);
  ASSERT_EQ(answers.size(), 3u);
  EXPECT_FALSE(answers[0].has_error()) << answers[0].error().message();
  EXPECT_EQ(answers[1].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_NE(answers[1].error().message().find("not the header's size_bytes"), std::string::npos)
      << answers[1].error().message();
  EXPECT_FALSE(answers[2].has_error()) << answers[2].error().message();
  EXPECT_EQ(rpc.ClipCount(), 4);
  EXPECT_EQ(d.Stop(), 0);
}

TEST(UploadLimits, ABudgetBelowOneUploadAtTheCapsIsRefusedAtStart) {
  TempDir dir("upload_limits_budget_start");
  const std::string cmd = ShellQuote((BinDir() / "motiondbd").string()) +
                          " --listen 127.0.0.1:0 --db " +
                          ShellQuote((dir.path() / "db.sqlite").string()) +
                          " --max-clip-bytes 4194304 --max-values 100000"
                          " --max-upload-memory-bytes 6000000 >/dev/null 2>&1 </dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2);
}

// The streams' bytes are freed on gRPC's threads and handed back by the watchdog's malloc_trim,
// except what lies at the top of a thread's malloc arena (glibc trims those only past
// M_TRIM_THRESHOLD, server/main.cc): how much stays varies with the heap's layout, 1-50 MB here,
// the most with other tests beside it. So the test asks that most memory comes back and that,
// over three rounds of idle streams, it is used again instead of piling up (a leak would add
// 96 MB a round).
TEST(UploadLimits, IdleUploadStreamsAreClosedAndTheirMemoryReleased) {
  TempDir dir("upload_limits_idle");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--upload-idle-timeout-seconds", "1"}));
  Rpc rpc(d.address());
  constexpr int kStreams = 24;
  constexpr int kMb = 4;
  constexpr long kHeldKib = kStreams * kMb * 1024;
  const long base_kib = RssKib(d.pid());
  struct Round {
    long open_kib = 0;
    long after_kib = 0;
    double closed_s = 0;
  };
  std::vector<Round> rounds(3);
  for (Round& r : rounds) {
    std::vector<std::unique_ptr<HeldUpload>> streams;
    for (int i = 0; i < kStreams; ++i) streams.push_back(std::make_unique<HeldUpload>(rpc, kMb));
    // The chunks are in the daemon once its memory shows them (a loaded machine takes longer
    // than the 300 ms that are usually enough).
    r.open_kib = RssKib(d.pid());
    for (const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
         std::chrono::steady_clock::now() < until && r.open_kib - base_kib <= kHeldKib / 2;
         r.open_kib = RssKib(d.pid())) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // The server must close each silent stream by itself.
    const auto t0 = std::chrono::steady_clock::now();
    for (auto& s : streams) {
      const grpc::Status status = s->Finish();
      EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << Describe(status);
    }
    r.closed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    streams.clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // the watchdog trims the heap
    r.after_kib = RssKib(d.pid());
    std::printf(
        "[ measured ] %d idle streams x %d MB: VmRSS start %ld MB, open %ld MB, %.1f s later "
        "all closed, then %ld MB\n",
        kStreams, kMb, base_kib / 1024, r.open_kib / 1024, r.closed_s, r.after_kib / 1024);
    EXPECT_LT(r.closed_s, 20.0);  // not the client's 60 s deadline
    EXPECT_GT(r.open_kib - base_kib, kHeldKib / 2) << "the streams' bytes were held";
    EXPECT_LT(r.after_kib - base_kib, kHeldKib * 3 / 4) << "the memory was not released";
  }
  // The third round holds what the second held: the memory the rounds before left was used
  // again (the first round's figures are lower, as the heap is still growing then).
  EXPECT_LT(rounds[2].open_kib - rounds[1].open_kib, kHeldKib / 2);
  EXPECT_LT(rounds[2].after_kib - rounds[1].after_kib, kHeldKib / 2);
  EXPECT_NE(d.LogText().find("closed by the server: no message for 1.0 s"), std::string::npos)
      << d.LogText();
  EXPECT_EQ(rpc.ClipCount(), 0);
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace motiondb::testing
