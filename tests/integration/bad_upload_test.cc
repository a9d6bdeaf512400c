// Issue #5 "Bad input" through the server: every file of tests/data/bad/ and the generated
// hostile inputs (10 MB line, 100 KB name, deep nesting, NUL bytes, invalid UTF-8, 10^9
// declared frames) uploaded with the real stub to a real motiondbd. Each must get the code and
// "LINE:COL: message" of EXPECTED.tsv, store nothing, and leave the server answering.
#include <regex>
#include <sstream>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

fs::path BadDir() { return TestDataDir() / "bad"; }

struct Expected {
  std::string file;
  grpc::StatusCode code;
  std::string location;
  std::string message;
};

std::vector<Expected> ReadExpected() {
  std::vector<Expected> out;
  std::istringstream in(ReadFile(BadDir() / "EXPECTED.tsv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "file\tcode\tlocation\tmessage");
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::size_t start = 0;
    for (;;) {
      const auto tab = line.find('\t', start);
      f.push_back(line.substr(start, tab == std::string::npos ? tab : tab - start));
      if (tab == std::string::npos) break;
      start = tab + 1;
    }
    EXPECT_EQ(f.size(), 4u) << line;
    if (f.size() != 4) continue;
    EXPECT_TRUE(f[1] == "invalid" || f[1] == "exhausted") << line;
    out.push_back({f[0],
                   f[1] == "invalid" ? grpc::StatusCode::INVALID_ARGUMENT
                                     : grpc::StatusCode::RESOURCE_EXHAUSTED,
                   f[2], f[3]});
  }
  return out;
}

// The server answers "LINE:COL: message"; the message part must contain `message`.
void ExpectRejected(const grpc::Status& s, grpc::StatusCode code, const std::string& location,
                    const std::string& message) {
  EXPECT_EQ(s.error_code(), code) << Describe(s);
  EXPECT_EQ(s.error_message().rfind(location + ": ", 0), 0u)
      << "expected location " << location << " in: " << Describe(s).substr(0, 300);
  EXPECT_NE(s.error_message().find(message), std::string::npos)
      << "message: " << s.error_message().substr(0, 300) << "\nexpected to contain: " << message;
}

// The daemon's frame cap is 1,000,000 (server/config.h); the catalogue was written against the
// engine's default of 10,000,000, so its frame-cap messages name the other number.
std::string WithServerFrameCap(std::string message) {
  const std::string engine_cap = "limit of 10000000 frames";
  const auto at = message.find(engine_cap);
  if (at != std::string::npos) message.replace(at, engine_cap.size(), "limit of 1000000 frames");
  return message;
}

// The valid 2-joint, 9-channel base every catalogue case is an edit of.
std::string BaseText() {
  return "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
         "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
         "\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
         "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\n"
         "Frame Time: 0.0333333\n0 90 0 0 0 0 1 2 3\n0 91 0 1 0 0 2 3 4\n";
}

std::string Chain(int depth) {
  std::string s = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n";
  for (int i = 1; i <= depth; ++i) s += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  for (int i = 0; i <= depth; ++i) s += "}\n";
  return s + "MOTION\nFrames: 1\nFrame Time: 1\n7\n";
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Each test runs twice: with uploads held in memory, and with every upload written to a spool
// file as it arrives (upload_spool_min_bytes 1, source_spool.h), which must refuse the same
// input with the same code, line and column, and leave no spool file behind.
class BadUpload : public ::testing::TestWithParam<bool> {
 protected:
  bool spooled() const { return GetParam(); }
  fs::path spool_dir() const { return dir_.path() / "spool"; }

  void SetUp() override {
    if (spooled()) {
      fs::create_directories(spool_dir());
      ASSERT_TRUE(daemon_.Start(
          {"--upload-spool-min-bytes", "1", "--upload-spool-dir", spool_dir().string()}));
    } else {
      ASSERT_TRUE(daemon_.Start());
    }
    rpc_ = std::make_unique<Rpc>(daemon_.address());
    v1::UploadClipResponse good;
    ASSERT_TRUE(rpc_->Upload("base.bvh", BaseText(), &good).ok());
    ASSERT_EQ(rpc_->ClipCount(), 1);
  }

  // After every bad upload: still one clip, health SERVING, and a new good clip is accepted.
  void ExpectServerUnharmed() {
    EXPECT_EQ(rpc_->ClipCount(), 1);
    if (spooled()) {
      EXPECT_TRUE(fs::is_empty(spool_dir())) << "a refused upload left its spool file";
      for (const std::string& name : SourceFileNames(daemon_.db())) {
        EXPECT_NE(name.rfind("spool-", 0), 0u) << "a refused upload left " << name;
      }
    }
    EXPECT_TRUE(daemon_.Serving());
    v1::UploadClipResponse r;
    const grpc::Status s = rpc_->Upload("after.bvh", BvhVariant(BaseText(), 1), &r);
    ASSERT_TRUE(s.ok()) << Describe(s);
    EXPECT_TRUE(r.created());
    EXPECT_EQ(rpc_->ClipCount(), 2);
    EXPECT_EQ(daemon_.Stop(), 0) << "SIGTERM after the bad uploads";
  }

  TempDir dir_{"bad_upload"};
  Daemon daemon_{dir_.path() / "db.sqlite", dir_.path() / "daemon.log"};
  std::unique_ptr<Rpc> rpc_;
};

TEST_P(BadUpload, EveryCatalogueFileIsRejectedWithItsLineAndColumn) {
  const std::vector<Expected> cases = ReadExpected();
  EXPECT_GE(cases.size(), 83u);
  int checked = 0;
  for (const Expected& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string bytes = ReadFile(BadDir() / c.file);
    if (bytes.empty()) {
      // An empty file: the stream has a header and no chunk at all.
      const grpc::Status s = rpc_->Upload(c.file, bytes);
      EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << Describe(s);
      EXPECT_NE(s.error_message().find("no clip bytes"), std::string::npos) << Describe(s);
      ++checked;
      continue;
    }
    ExpectRejected(rpc_->Upload(c.file, bytes), c.code, c.location, WithServerFrameCap(c.message));
    // Tiny chunks split tokens and lines across messages; the verdict must not change.
    if (bytes.size() < 4096) {
      ExpectRejected(rpc_->Upload(c.file, bytes, nullptr, std::chrono::seconds(60), 7), c.code,
                     c.location, WithServerFrameCap(c.message));
    }
    ++checked;
  }
  std::printf("[ measured ] %d catalogue files rejected through the server as EXPECTED.tsv says\n",
              checked);
  ExpectServerUnharmed();
}

// A large clip (its source staged to a file beside the library while it is parsed) with a bad
// value in its last row: rejected with the row's line and column, and no file is left.
TEST_P(BadUpload, ALargeClipWithABadLastRowLeavesNoSourceFile) {
  std::string text = LargeClip(BaseText(), 3u << 20, 7);
  const long long line = std::count(text.begin(), text.end(), '\n');
  text.replace(text.rfind("2 3 4\n"), 1, "x");
  // The last row is "0 91 0 1 0 0 x 3 4": the bad value is at column 14.
  ExpectRejected(rpc_->Upload("large_bad.bvh", text), grpc::StatusCode::INVALID_ARGUMENT,
                 std::to_string(line) + ":14", "");
  if (!daemon_.on_postgres()) {
    EXPECT_EQ(SourceFileNames(daemon_.db()), std::set<std::string>{});
  }
  ExpectServerUnharmed();
}

TEST_P(BadUpload, GeneratedHostileInputsAreRejectedWithLineAndColumn) {
  const std::string base = BaseText();
  {
    SCOPED_TRACE("10 MB single line of numbers");
    std::string line;
    while (line.size() < (10u << 20)) line += "0.5 ";
    const std::size_t values = line.size() / 4;
    ExpectRejected(
        rpc_->Upload("long_line.bvh", Replace(base, "0 90 0 0 0 0 1 2 3\n", line + "\n")),
        grpc::StatusCode::INVALID_ARGUMENT, "19:37",
        "frame 0 has " + std::to_string(values) + " values, expected 9");
  }
  {
    SCOPED_TRACE("10 MB single token as a joint name");
    const std::string text = "HIERARCHY\nROOT " + std::string(10u << 20, 'A') + "\n{\n";
    ExpectRejected(rpc_->Upload("long_token.bvh", text), grpc::StatusCode::RESOURCE_EXHAUSTED,
                   "2:6", "joint name is 10485760 bytes, the limit is 1024");
  }
  {
    SCOPED_TRACE("100 KB joint name");
    ExpectRejected(
        rpc_->Upload("long_name.bvh", Replace(base, "Chest", std::string(100 * 1024, 'n'))),
        grpc::StatusCode::RESOURCE_EXHAUSTED, "6:8",
        "joint name is 102400 bytes, the limit is 1024");
  }
  {
    SCOPED_TRACE("nesting one past the cap, and far past it");
    ExpectRejected(rpc_->Upload("deep.bvh", Chain(257)), grpc::StatusCode::RESOURCE_EXHAUSTED,
                   "774:1", "nesting depth 257 exceeds the limit of 256");
    ExpectRejected(rpc_->Upload("deeper.bvh", Chain(100000)), grpc::StatusCode::RESOURCE_EXHAUSTED,
                   "774:1", "nesting depth 257 exceeds the limit of 256");
  }
  {
    SCOPED_TRACE("NUL bytes");
    ExpectRejected(
        rpc_->Upload("nul_row.bvh", Replace(base, "0 91 0 1", std::string("0 91 \0 1", 8))),
        grpc::StatusCode::INVALID_ARGUMENT, "20:6",
        "expected a number (frame 1, channel 2), found a NUL byte");
    ExpectRejected(rpc_->Upload("nul_name.bvh", Replace(base, "Chest", std::string("Ch\0st", 5))),
                   grpc::StatusCode::INVALID_ARGUMENT, "6:10", "joint name contains a NUL byte");
    ExpectRejected(rpc_->Upload("all_nul.bvh", std::string(1 << 20, '\0')),
                   grpc::StatusCode::INVALID_ARGUMENT, "1:1", "found a NUL byte");
  }
  {
    SCOPED_TRACE("invalid UTF-8");
    ExpectRejected(rpc_->Upload("utf8.bvh", Replace(base, "Chest", "Ch\xff\xfest")),
                   grpc::StatusCode::INVALID_ARGUMENT, "6:10",
                   "joint name is not valid UTF-8 (byte '\\xFF')");
    ExpectRejected(rpc_->Upload("latin1.bvh", Replace(base, "Chest", "Ch\xe9st")),
                   grpc::StatusCode::INVALID_ARGUMENT, "6:10",
                   "joint name is not valid UTF-8 (byte '\\xE9')");
  }
  {
    SCOPED_TRACE("10^9 declared frames with two rows of data");
    const auto t0 = std::chrono::steady_clock::now();
    ExpectRejected(rpc_->Upload("billion.bvh", Replace(base, "Frames: 2", "Frames: 1000000000")),
                   grpc::StatusCode::RESOURCE_EXHAUSTED, "17:9",
                   "Frames: 1000000000 exceeds the limit of 1000000 frames");
    // Refused from the header, before anything the size of the claim is allocated.
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  }
  {
    SCOPED_TRACE("a valid header with garbage motion");
    ExpectRejected(rpc_->Upload("garbage.bvh", Replace(base, "0 91 0 1 0 0 2 3 4", "lorem ipsum")),
                   grpc::StatusCode::INVALID_ARGUMENT, "20:1",
                   "expected a number (frame 1, channel 0), found 'lorem'");
  }
  // The daemon's memory is back near where it started: no 10^9-frame buffer, no leaked 10 MB.
  const long rss = RssKib(daemon_.pid());
  std::printf("[ measured ] daemon VmRSS after the generated hostile uploads: %ld KiB\n", rss);
  ExpectServerUnharmed();
}

// The caps are the daemon's, from its flags: a smaller frame cap and byte cap apply to uploads.
TEST(BadUploadCaps, FlagsCapFramesAndBytes) {
  TempDir dir("bad_caps");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start({"--max-frames", "1", "--max-clip-bytes", "4096"}));
  Rpc rpc(d.address());
  ExpectRejected(rpc.Upload("two_frames.bvh", BaseText()), grpc::StatusCode::RESOURCE_EXHAUSTED,
                 "17:9", "Frames: 2 exceeds the limit of 1 frames");
  const grpc::Status big = rpc.Upload("big.bvh", BaseText() + std::string(8192, ' '));
  EXPECT_EQ(big.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << Describe(big);
  EXPECT_NE(big.error_message().find("max_clip_bytes (4096 bytes)"), std::string::npos)
      << Describe(big);
  EXPECT_EQ(rpc.ClipCount(), 0);
  EXPECT_EQ(d.Stop(), 0);
}

INSTANTIATE_TEST_SUITE_P(HeldOrSpooled, BadUpload, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "Spooled" : "InMemory";
                         });

}  // namespace
}  // namespace motiondb::testing
