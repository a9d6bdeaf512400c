// The MotionDb service in process: a real Daemon (SQLite in a temp dir, loopback port 0) driven
// through a generated stub. Covers every RPC and a validity matrix of bad requests.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include "engine/blend.h"
#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "server/server.h"
#include "server/service_impl.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/test_support.h"

namespace motiondb::server {
namespace {

namespace fs = std::filesystem;
using ::motiondb::testing::ReadFile;
using ::motiondb::testing::TestDataDir;

std::string Fixture(const std::string& name) { return ReadFile(TestDataDir() / "server" / name); }

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override { StartDaemon(ServerConfig{}); }
  void TearDown() override {
    daemon_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  void StartDaemon(ServerConfig config) {
    daemon_.reset();
    if (dir_.empty()) {
      dir_ = fs::temp_directory_path() /
             ("motiondb_service_test_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name());
      fs::remove_all(dir_);
      fs::create_directories(dir_);
    }
    config.listen = "127.0.0.1:0";
    config.db = (dir_ / "db.sqlite").string();
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_lines_);
    log_ = std::make_unique<Log>(std::make_shared<spdlog::logger>("test", sink), false);
    auto d = Daemon::Start(config, *log_);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    daemon_ = std::move(d).value();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(-1);
    args.SetMaxSendMessageSize(-1);
    channel_ = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(daemon_->port()),
                                         grpc::InsecureChannelCredentials(), args);
    stub_ = v1::MotionDb::NewStub(channel_);
  }

  // Streams header + bytes (in chunk-sized pieces) and returns the final status.
  grpc::Status Upload(const std::string& name, const std::string& bytes,
                      v1::UploadClipResponse* resp, std::size_t chunk = 1 << 20) {
    grpc::ClientContext ctx;
    auto w = stub_->UploadClip(&ctx, resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    (*m.mutable_header()->mutable_tags())["set"] = "fixtures";
    w->Write(m);
    for (std::size_t off = 0; off < bytes.size(); off += chunk) {
      m.set_chunk(bytes.substr(off, chunk));
      if (!w->Write(m)) break;
    }
    w->WritesDone();
    return w->Finish();
  }

  std::string MustUpload(const std::string& fixture) {
    v1::UploadClipResponse resp;
    grpc::Status st = Upload(fixture, Fixture(fixture), &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp.id();
  }

  std::int64_t ClipCount() {
    grpc::ClientContext ctx;
    v1::GetStatsResponse resp;
    EXPECT_TRUE(stub_->GetStats(&ctx, {}, &resp).ok());
    return resp.clips();
  }

  fs::path dir_;
  std::ostringstream log_lines_;
  std::unique_ptr<Log> log_;
  std::unique_ptr<Daemon> daemon_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

TEST_F(ServiceTest, UploadIsContentAddressedAndDownloadReturnsTheSameBytes) {
  const std::string bytes = Fixture("chain_walk.bvh");
  v1::UploadClipResponse first, second;
  // 100-byte chunks: many messages for one clip.
  ASSERT_TRUE(Upload("walk", bytes, &first, 100).ok());
  EXPECT_TRUE(first.created());
  EXPECT_TRUE(std::regex_match(first.id(), std::regex("[0-9a-f]{64}"))) << first.id();
  EXPECT_EQ(first.clip().frames(), 12);
  EXPECT_EQ(first.clip().joints(), 4);
  EXPECT_EQ(first.clip().channels(), 15);
  EXPECT_EQ(first.clip().size_bytes(), static_cast<std::int64_t>(bytes.size()));
  EXPECT_EQ(first.clip().tags().at("set"), "fixtures");
  ASSERT_TRUE(Upload("walk again", bytes, &second).ok());
  EXPECT_FALSE(second.created());
  EXPECT_EQ(second.id(), first.id());
  EXPECT_EQ(second.clip().name(), "walk");  // the first upload's metadata is kept
  EXPECT_EQ(ClipCount(), 1);

  grpc::ClientContext ctx;
  v1::DownloadClipRequest req;
  req.set_id(first.id());
  req.set_chunk_bytes(64);
  auto reader = stub_->DownloadClip(&ctx, req);
  v1::DownloadClipResponse msg;
  std::string got;
  int messages = 0;
  while (reader->Read(&msg)) {
    if (messages++ == 0) {
      EXPECT_EQ(msg.clip().id(), first.id());
    }
    got += msg.chunk();
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(got, bytes);
  // 64 is below the floor of 64 KiB (proto DownloadClipRequest.chunk_bytes): one message.
  EXPECT_EQ(messages, 1);
}

// chain_walk.bvh with its data rows repeated to `frames` frames.
std::string LongWalk(int frames) {
  const std::string walk = Fixture("chain_walk.bvh");
  const std::size_t rows_at = walk.find('\n', walk.find("Frame Time:")) + 1;
  std::string rows = walk.substr(rows_at);
  if (!rows.empty() && rows.back() != '\n') rows += '\n';
  const int per = static_cast<int>(std::count(rows.begin(), rows.end(), '\n'));
  std::string text = walk.substr(0, rows_at);
  text.replace(text.find("Frames: 12"), 10, "Frames: " + std::to_string(frames));
  for (int f = 0; f < frames; f += per) text += rows;
  return text;
}

TEST_F(ServiceTest, DownloadClipChunkBytesHasAFloor) {
  // ~300 KB, stored compressed (storage/source_codec.h): chunk_bytes = 1 once made one message
  // per byte, each decompressing the whole source again.
  const std::string bytes = LongWalk(12 * 600);
  ASSERT_GT(bytes.size(), 200000u);
  v1::UploadClipResponse up;
  ASSERT_TRUE(Upload("long walk", bytes, &up).ok());
  for (int asked : {1, 1000, 65536, 100000}) {
    grpc::ClientContext ctx;
    v1::DownloadClipRequest req;
    req.set_id(up.id());
    req.set_chunk_bytes(asked);
    auto reader = stub_->DownloadClip(&ctx, req);
    v1::DownloadClipResponse msg;
    std::string got;
    int messages = 0;
    while (reader->Read(&msg)) {
      ++messages;
      got += msg.chunk();
    }
    ASSERT_TRUE(reader->Finish().ok());
    EXPECT_EQ(got, bytes);
    const std::size_t chunk = std::max<std::size_t>(asked, 65536);
    EXPECT_EQ(messages, static_cast<int>((bytes.size() + chunk - 1) / chunk)) << asked;
  }
}

TEST_F(ServiceTest, EveryCallIsLoggedWithIdMethodCodeAndLatency) {
  MustUpload("chain_walk.bvh");
  grpc::ClientContext ctx;
  v1::GetClipResponse resp;
  v1::GetClipRequest req;
  req.set_id(std::string(64, '0'));
  EXPECT_EQ(stub_->GetClip(&ctx, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  const std::string lines = log_lines_.str();
  EXPECT_TRUE(std::regex_search(
      lines, std::regex("call id=\\d+ method=UploadClip code=OK latency_ms=[0-9.]+")))
      << lines;
  EXPECT_TRUE(std::regex_search(lines, std::regex("method=GetClip code=NOT_FOUND .*error=")))
      << lines;
}

TEST_F(ServiceTest, UploadValidityMatrix) {
  const std::string good = Fixture("chain_walk.bvh");
  struct Case {
    const char* what;
    std::vector<v1::UploadClipRequest> messages;
    grpc::StatusCode code;
  };
  v1::UploadClipRequest header, chunk, bad_chunk, empty_name;
  header.mutable_header()->set_name("x");
  chunk.set_chunk(good);
  bad_chunk.set_chunk(Fixture("bad_channel.bvh"));
  empty_name.mutable_header()->set_name("");
  v1::UploadClipRequest bad_settings = header;
  bad_settings.mutable_header()->mutable_settings()->set_clusters(-1);
  const Case cases[] = {
      {"empty stream", {}, grpc::StatusCode::INVALID_ARGUMENT},
      {"chunk before header", {chunk}, grpc::StatusCode::INVALID_ARGUMENT},
      {"two headers", {header, header, chunk}, grpc::StatusCode::INVALID_ARGUMENT},
      {"header only", {header}, grpc::StatusCode::INVALID_ARGUMENT},
      {"malformed BVH", {header, bad_chunk}, grpc::StatusCode::INVALID_ARGUMENT},
      {"empty name", {empty_name, chunk}, grpc::StatusCode::INVALID_ARGUMENT},
      {"negative clusters", {bad_settings, chunk}, grpc::StatusCode::INVALID_ARGUMENT},
  };
  for (const Case& c : cases) {
    grpc::ClientContext ctx;
    v1::UploadClipResponse resp;
    auto w = stub_->UploadClip(&ctx, &resp);
    for (const auto& m : c.messages) w->Write(m);
    w->WritesDone();
    grpc::Status st = w->Finish();
    EXPECT_EQ(st.error_code(), c.code) << c.what << ": " << st.error_message();
    EXPECT_FALSE(st.error_message().empty()) << c.what;
  }
  EXPECT_EQ(ClipCount(), 0);  // a failed upload leaves nothing behind
}

TEST_F(ServiceTest, MalformedBvhNamesLineAndColumn) {
  v1::UploadClipResponse resp;
  grpc::Status st = Upload("bad", Fixture("bad_channel.bvh"), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // The bad channel name is on line 9.
  EXPECT_TRUE(std::regex_search(st.error_message(), std::regex("^9:\\d+: "))) << st.error_message();
}

TEST_F(ServiceTest, ClipLargerThanTheCapIsResourceExhausted) {
  ServerConfig config;
  config.max_clip_bytes = 200;
  StartDaemon(config);
  v1::UploadClipResponse resp;
  grpc::Status st = Upload("big", Fixture("chain_walk.bvh"), &resp, 64);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_NE(st.error_message().find("200"), std::string::npos) << st.error_message();
  EXPECT_EQ(ClipCount(), 0);
}

// UploadClips in process (so the sanitizer builds run its handler and WorkPool): groups of
// two, a bad clip and a too-large one answered with their own errors, the others stored.
TEST_F(ServiceTest, UploadClipsAnswersEveryClipInOrder) {
  ServerConfig config;
  config.max_batch_clips = 2;
  config.max_clip_bytes = 4096;
  StartDaemon(config);
  const std::string walk = Fixture("chain_walk.bvh");
  ASSERT_LE(walk.size(), 4096u);
  std::string big = walk;
  while (big.size() <= 4096) big += walk;
  const std::vector<std::pair<std::string, std::string>> clips = {
      {"walk", walk},
      {"bad", Fixture("bad_channel.bvh")},
      {"big", big},
      {"walk-again", walk},
      {"sway", Fixture("chain_sway.bvh")}};
  grpc::ClientContext ctx;
  auto stream = stub_->UploadClips(&ctx);
  for (const auto& [name, bytes] : clips) {
    v1::UploadClipsRequest m;
    m.mutable_header()->set_name(name);
    ASSERT_TRUE(stream->Write(m));
    for (std::size_t off = 0; off < bytes.size(); off += 100) {
      m.set_chunk(bytes.substr(off, 100));
      ASSERT_TRUE(stream->Write(m));
    }
  }
  stream->WritesDone();
  std::vector<v1::UploadClipsResponse> answers;
  v1::UploadClipsResponse r;
  while (stream->Read(&r)) answers.push_back(r);
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_EQ(answers.size(), clips.size());
  for (std::size_t i = 0; i < answers.size(); ++i) {
    EXPECT_EQ(answers[i].index(), static_cast<int>(i));
    EXPECT_EQ(answers[i].name(), clips[i].first);
  }
  EXPECT_TRUE(answers[0].created()) << answers[0].error().message();
  EXPECT_EQ(answers[1].error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_TRUE(std::regex_search(answers[1].error().message(), std::regex("^9:\\d+: ")))
      << answers[1].error().message();
  EXPECT_EQ(answers[2].error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  EXPECT_FALSE(answers[3].created());
  EXPECT_EQ(answers[3].id(), answers[0].id());
  EXPECT_TRUE(answers[4].created()) << answers[4].error().message();
  EXPECT_EQ(ClipCount(), 2);
}

TEST_F(ServiceTest, TooManyFramesIsResourceExhausted) {
  ServerConfig config;
  config.max_frames = 5;
  StartDaemon(config);
  v1::UploadClipResponse resp;
  grpc::Status st = Upload("long", Fixture("chain_walk.bvh"), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_EQ(ClipCount(), 0);
}

TEST_F(ServiceTest, IdValidityMatrix) {
  const std::string unknown(64, 'a');
  const std::pair<std::string, grpc::StatusCode> ids[] = {
      // A clip is named by a handle (server/clip_handle.h): an empty one is malformed; any
      // other that matches no id, id prefix or name is simply not found.
      {"", grpc::StatusCode::INVALID_ARGUMENT},
      {"xyz", grpc::StatusCode::NOT_FOUND},
      {std::string(64, 'A'), grpc::StatusCode::NOT_FOUND},
      {unknown, grpc::StatusCode::NOT_FOUND},
  };
  for (const auto& [id, code] : ids) {
    {
      grpc::ClientContext ctx;
      v1::GetClipRequest req;
      req.set_id(id);
      v1::GetClipResponse resp;
      EXPECT_EQ(stub_->GetClip(&ctx, req, &resp).error_code(), code) << "GetClip " << id;
    }
    {
      grpc::ClientContext ctx;
      v1::DeleteClipRequest req;
      req.set_id(id);
      v1::DeleteClipResponse resp;
      EXPECT_EQ(stub_->DeleteClip(&ctx, req, &resp).error_code(), code) << "DeleteClip " << id;
    }
    {
      grpc::ClientContext ctx;
      v1::DownloadClipRequest req;
      req.set_id(id);
      auto r = stub_->DownloadClip(&ctx, req);
      v1::DownloadClipResponse m;
      while (r->Read(&m)) {
      }
      EXPECT_EQ(r->Finish().error_code(), code) << "DownloadClip " << id;
    }
    {
      grpc::ClientContext ctx;
      v1::RecommendEditsRequest req;
      req.set_id(id);
      v1::RecommendEditsResponse resp;
      EXPECT_EQ(stub_->RecommendEdits(&ctx, req, &resp).error_code(), code) << id;
    }
    {
      grpc::ClientContext ctx;
      v1::FindSimilarRequest req;
      req.set_clip_id(id);
      v1::FindSimilarResponse resp;
      EXPECT_EQ(stub_->FindSimilar(&ctx, req, &resp).error_code(), code) << id;
    }
  }
}

TEST_F(ServiceTest, ListFiltersAndPages) {
  MustUpload("chain_walk.bvh");
  MustUpload("chain_sway.bvh");
  MustUpload("two_joint_other.bvh");
  std::vector<std::string> names;
  v1::ListClipsRequest req;
  req.set_page_size(2);
  int pages = 0;
  while (true) {
    grpc::ClientContext ctx;
    v1::ListClipsResponse resp;
    ASSERT_TRUE(stub_->ListClips(&ctx, req, &resp).ok());
    ++pages;
    for (const auto& c : resp.clips()) names.push_back(c.name());
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  EXPECT_EQ(pages, 2);
  EXPECT_EQ(names,
            (std::vector<std::string>{"chain_sway.bvh", "chain_walk.bvh", "two_joint_other.bvh"}));

  grpc::ClientContext ctx;
  v1::ListClipsRequest prefix;
  prefix.set_name_prefix("chain_");
  (*prefix.mutable_tags())["set"] = "fixtures";
  v1::ListClipsResponse resp;
  ASSERT_TRUE(stub_->ListClips(&ctx, prefix, &resp).ok());
  EXPECT_EQ(resp.clips_size(), 2);

  grpc::ClientContext ctx2;
  v1::ListClipsRequest bad;
  bad.set_page_token("not a token");
  EXPECT_EQ(stub_->ListClips(&ctx2, bad, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(ServiceTest, GetClipAndRecommendDescribeTheSignature) {
  const std::string id = MustUpload("chain_walk.bvh");
  grpc::ClientContext ctx;
  v1::GetClipRequest req;
  req.set_id(id);
  req.set_include_signature(true);
  v1::GetClipResponse resp;
  ASSERT_TRUE(stub_->GetClip(&ctx, req, &resp).ok());
  const auto& sig = resp.signature();
  ASSERT_EQ(sig.joints_size(), 4);
  EXPECT_EQ(sig.joints(0).name(), "Hips");
  EXPECT_EQ(sig.settings().energy_mode(), v1::ENERGY_MODE_ROTVEC);
  EXPECT_EQ(sig.settings().normalization(), v1::NORMALIZATION_PER_SECOND);
  EXPECT_GE(sig.clusters_size(), 1);
  EXPECT_GE(sig.major_joints_size(), 1);

  grpc::ClientContext ctx2;
  v1::RecommendEditsRequest rreq;
  rreq.set_id(id);
  v1::RecommendEditsResponse rec;
  ASSERT_TRUE(stub_->RecommendEdits(&ctx2, rreq, &rec).ok());
  EXPECT_EQ(rec.major_joints_size() + rec.minor_joints_size(), 4);
  EXPECT_EQ(rec.major_joints_size(), sig.major_joints_size());
  for (const auto& m : rec.minor_joints()) {
    EXPECT_GE(m.cluster(), 1);
    EXPECT_GE(m.limit().may_fall(), 0.0);
  }
  EXPECT_NE(rec.recommendation().find("DIFFERENT"), std::string::npos);
}

TEST_F(ServiceTest, AnalyzeStoresNothing) {
  grpc::ClientContext ctx;
  v1::AnalyzeResponse resp;
  auto w = stub_->Analyze(&ctx, &resp);
  v1::AnalyzeRequest m;
  m.mutable_header()->set_name("walk");
  m.mutable_header()->mutable_settings()->set_energy_mode(v1::ENERGY_MODE_EULER);
  w->Write(m);
  m.set_chunk(Fixture("chain_walk.bvh"));
  w->Write(m);
  w->WritesDone();
  ASSERT_TRUE(w->Finish().ok());
  EXPECT_EQ(resp.joints(), 4);
  EXPECT_EQ(resp.signature().settings().energy_mode(), v1::ENERGY_MODE_EULER);
  EXPECT_EQ(ClipCount(), 0);
}

TEST_F(ServiceTest, FindSimilarRanksAndExcludesTheQuery) {
  const std::string walk = MustUpload("chain_walk.bvh");
  MustUpload("chain_sway.bvh");
  MustUpload("two_joint_other.bvh");
  {
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_clip_id(walk);
    v1::FindSimilarResponse resp;
    ASSERT_TRUE(stub_->FindSimilar(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.query(), walk);
    ASSERT_EQ(resp.results_size(), 2);
    for (int i = 0; i < resp.results_size(); ++i) {
      EXPECT_NE(resp.results(i).clip().id(), walk);
      if (i > 0) {
        const auto& p = resp.results(i - 1);
        const auto& r = resp.results(i);
        EXPECT_TRUE(p.similar() >= r.similar());
        if (p.similar() == r.similar()) {
          EXPECT_LE(p.distance(), r.distance());
        }
      }
    }
  }
  {
    // By bytes: the same file finds its stored twin at distance 0, and it is similar.
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_bvh(Fixture("chain_walk.bvh"));
    req.set_limit(1);
    v1::FindSimilarResponse resp;
    ASSERT_TRUE(stub_->FindSimilar(&ctx, req, &resp).ok());
    ASSERT_EQ(resp.results_size(), 1);
    EXPECT_EQ(resp.results(0).clip().id(), walk);
    EXPECT_TRUE(resp.results(0).similar());
    EXPECT_DOUBLE_EQ(resp.results(0).distance(), 0.0);
    EXPECT_DOUBLE_EQ(resp.results(0).delta_energy(), 0.0);
  }
  const std::pair<const char*, v1::FindSimilarRequest> bad[] = {
      {"no query", v1::FindSimilarRequest()},
      {"negative limit",
       [&] {
         v1::FindSimilarRequest r;
         r.set_clip_id(walk);
         r.set_limit(-1);
         return r;
       }()},
      {"huge limit",
       [&] {
         v1::FindSimilarRequest r;
         r.set_clip_id(walk);
         r.set_limit(5000);
         return r;
       }()},
      {"bad rule",
       [&] {
         v1::FindSimilarRequest r;
         r.set_clip_id(walk);
         r.set_rule(static_cast<v1::SimilarityRule>(9));
         return r;
       }()},
      {"bad order",
       [&] {
         v1::FindSimilarRequest r;
         r.set_clip_id(walk);
         r.set_order(static_cast<v1::SimilarOrder>(7));
         return r;
       }()},
      {"bad bvh",
       [&] {
         v1::FindSimilarRequest r;
         r.set_bvh("HIERARCHY\nnonsense");
         return r;
       }()},
  };
  for (const auto& [what, req] : bad) {
    grpc::ClientContext ctx;
    v1::FindSimilarResponse resp;
    EXPECT_EQ(stub_->FindSimilar(&ctx, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << what;
  }
}

// A library of real clips for the ranking tests: every 3rd labelled Bandai clip (30 clips).
std::vector<fs::path> BandaiSample() {
  std::vector<fs::path> out;
  const auto files = ::motiondb::testing::CorpusFiles("labelled/bandai-namco-1");
  for (std::size_t i = 0; i < files.size(); i += 3) out.push_back(files[i]);
  return out;
}

// The BVH with every MOTION value moved by a small deterministic offset (+-0.02, 0): a near
// copy with other bytes, so it is stored as a new clip.
std::string NearCopy(const std::string& bvh) {
  const std::size_t motion = bvh.find("Frame Time:");
  std::string out = bvh.substr(0, bvh.find('\n', motion) + 1);
  std::istringstream lines(bvh.substr(out.size()));
  std::string line;
  int n = 0;
  char buf[64];
  while (std::getline(lines, line)) {
    std::istringstream values(line);
    double v;
    bool first = true;
    while (values >> v) {
      std::snprintf(buf, sizeof buf, "%s%.6f", first ? "" : " ", v + 0.02 * ((n++ % 3) - 1));
      out += buf;
      first = false;
    }
    out += '\n';
  }
  return out;
}

class ServiceRankingTest : public ServiceTest {
 protected:
  void UploadSample() {
    for (const fs::path& f : BandaiSample()) {
      v1::UploadClipResponse resp;
      grpc::Status st = Upload(f.filename().string(), ReadFile(f), &resp);
      ASSERT_TRUE(st.ok()) << f << ": " << st.error_message();
      ids_.push_back(resp.id());
    }
  }
  v1::FindSimilarResponse Find(const std::string& id, v1::SimilarOrder order, int limit = 100) {
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_clip_id(id);
    req.set_limit(limit);
    req.set_order(order);
    v1::FindSimilarResponse resp;
    grpc::Status st = stub_->FindSimilar(&ctx, req, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp;
  }
  std::vector<std::string> ids_;
};

TEST_F(ServiceRankingTest, DefaultOrderPutsVerdictSimilarFirst) {
  MOTIONDB_REQUIRE_CORPUS();
  UploadSample();
  int queries_with_both = 0;
  for (const std::string& q : ids_) {
    const auto resp = Find(q, v1::SIMILAR_ORDER_VERDICT_FIRST);
    ASSERT_EQ(resp.results_size(), static_cast<int>(ids_.size()) - 1);
    bool seen_dissimilar = false, seen_similar = false;
    for (int i = 0; i < resp.results_size(); ++i) {
      const auto& r = resp.results(i);
      EXPECT_NE(r.clip().id(), q);
      if (r.similar()) {
        EXPECT_FALSE(seen_dissimilar) << "a similar clip after a dissimilar one, rank " << i;
        seen_similar = true;
      } else {
        seen_dissimilar = true;
      }
      if (i > 0 && resp.results(i - 1).similar() == r.similar()) {
        EXPECT_LE(resp.results(i - 1).distance(), r.distance()) << i;
      }
    }
    if (seen_similar && seen_dissimilar) ++queries_with_both;
  }
  // The check above means something only if some answers mix both verdicts.
  EXPECT_GT(queries_with_both, 0);
}

TEST_F(ServiceRankingTest, DistanceOrderIsTheSameSetSortedByDistance) {
  MOTIONDB_REQUIRE_CORPUS();
  UploadSample();
  int reordered = 0;
  for (const std::string& q : ids_) {
    const auto verdict = Find(q, v1::SIMILAR_ORDER_VERDICT_FIRST);
    const auto distance = Find(q, v1::SIMILAR_ORDER_DISTANCE);
    ASSERT_EQ(distance.results_size(), verdict.results_size());
    std::map<std::string, std::pair<bool, double>> by_id;
    for (const auto& r : verdict.results()) by_id[r.clip().id()] = {r.similar(), r.distance()};
    bool same_order = true;
    for (int i = 0; i < distance.results_size(); ++i) {
      const auto& r = distance.results(i);
      auto it = by_id.find(r.clip().id());
      ASSERT_NE(it, by_id.end()) << r.clip().id();
      // Every field but the position is the same in both orders.
      EXPECT_EQ(it->second.first, r.similar());
      EXPECT_DOUBLE_EQ(it->second.second, r.distance());
      if (i > 0) {
        EXPECT_LE(distance.results(i - 1).distance(), r.distance()) << i;
      }
      if (verdict.results(i).clip().id() != r.clip().id()) same_order = false;
    }
    if (!same_order) ++reordered;
  }
  // On real clips the verdict reorders some answers (else both orders would be one).
  EXPECT_GT(reordered, 0);
}

TEST_F(ServiceRankingTest, UploadRebuildsTheCacheAndANearCopyComesFirst) {
  MOTIONDB_REQUIRE_CORPUS();
  UploadSample();
  const std::string original = ids_[3];
  const auto before = Find(original, v1::SIMILAR_ORDER_DISTANCE);
  ASSERT_EQ(before.results_size(), static_cast<int>(ids_.size()) - 1);
  const auto files = BandaiSample();
  v1::UploadClipResponse up;
  ASSERT_TRUE(Upload("near copy", NearCopy(ReadFile(files[3])), &up).ok());
  ASSERT_TRUE(up.created());
  const auto after = Find(original, v1::SIMILAR_ORDER_DISTANCE);
  ASSERT_EQ(after.results_size(), static_cast<int>(ids_.size()));
  EXPECT_EQ(after.results(0).clip().id(), up.id());
  // The copy finds its original first too.
  EXPECT_EQ(Find(up.id(), v1::SIMILAR_ORDER_DISTANCE).results(0).clip().id(), original);
  // A delete rebuilds as well: the copy is gone from the answer.
  {
    grpc::ClientContext ctx;
    v1::DeleteClipRequest req;
    req.set_id(up.id());
    v1::DeleteClipResponse resp;
    ASSERT_TRUE(stub_->DeleteClip(&ctx, req, &resp).ok());
  }
  const auto deleted = Find(original, v1::SIMILAR_ORDER_DISTANCE);
  ASSERT_EQ(deleted.results_size(), before.results_size());
  for (int i = 0; i < deleted.results_size(); ++i) {
    EXPECT_EQ(deleted.results(i).clip().id(), before.results(i).clip().id()) << i;
  }
}

// Uploads with non-default analysis settings store that signature too (in the same
// transaction), so similarity under those settings sees them.
TEST_F(ServiceTest, NonDefaultSettingsAreStoredAndSearchable) {
  std::vector<std::string> ids;
  for (const char* name : {"chain_walk.bvh", "chain_sway.bvh"}) {
    grpc::ClientContext ctx;
    v1::UploadClipResponse resp;
    auto w = stub_->UploadClip(&ctx, &resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    m.mutable_header()->mutable_settings()->set_energy_mode(v1::ENERGY_MODE_EULER);
    m.mutable_header()->mutable_settings()->set_normalization(v1::NORMALIZATION_NONE);
    w->Write(m);
    m.set_chunk(Fixture(name));
    w->Write(m);
    w->WritesDone();
    ASSERT_TRUE(w->Finish().ok());
    ids.push_back(resp.id());
  }
  MustUpload("two_joint_other.bvh");  // default settings only
  auto find = [&](v1::EnergyMode mode, v1::Normalization norm) {
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_clip_id(ids[0]);
    req.mutable_settings()->set_energy_mode(mode);
    req.mutable_settings()->set_normalization(norm);
    v1::FindSimilarResponse resp;
    EXPECT_TRUE(stub_->FindSimilar(&ctx, req, &resp).ok());
    return resp;
  };
  auto euler = find(v1::ENERGY_MODE_EULER, v1::NORMALIZATION_NONE);
  ASSERT_EQ(euler.results_size(), 1);
  EXPECT_EQ(euler.results(0).clip().id(), ids[1]);
  EXPECT_EQ(find(v1::ENERGY_MODE_UNSPECIFIED, v1::NORMALIZATION_UNSPECIFIED).results_size(), 2);
  // Settings no clip was analysed with: the query is computed, but there is nothing to match.
  EXPECT_EQ(find(v1::ENERGY_MODE_PAPER, v1::NORMALIZATION_NONE).results_size(), 0);
}

TEST_F(ServiceTest, BlendReturnsStoresAndRecordsProvenance) {
  const std::string a = MustUpload("chain_walk.bvh");
  const std::string b = MustUpload("chain_sway.bvh");
  v1::BlendRequest req;
  req.set_clip_a_id(a);
  req.set_clip_b_id(b);
  req.set_cut_a(6);
  req.set_cut_b(4);
  req.set_before(2);
  req.set_after(3);
  req.set_store(true);
  req.set_store_name("walk+sway");
  grpc::ClientContext ctx;
  v1::BlendResponse resp;
  grpc::Status st = stub_->Blend(&ctx, req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.frames(), 6 + (12 - 4));
  EXPECT_EQ(resp.t0(), 6);
  EXPECT_EQ(resp.t1(), 4);
  EXPECT_EQ(resp.t2(), 9);
  EXPECT_FALSE(resp.bvh().empty());
  ASSERT_FALSE(resp.stored_clip_id().empty());
  EXPECT_TRUE(resp.created());

  grpc::ClientContext ctx2;
  v1::GetClipRequest g;
  g.set_id(resp.stored_clip_id());
  v1::GetClipResponse stored;
  ASSERT_TRUE(stub_->GetClip(&ctx2, g, &stored).ok());
  EXPECT_EQ(stored.clip().name(), "walk+sway");
  EXPECT_EQ(stored.clip().frames(), resp.frames());
  ASSERT_EQ(stored.clip().provenance().parent_ids_size(), 2);
  EXPECT_EQ(stored.clip().provenance().parent_ids(0), a);
  EXPECT_EQ(stored.clip().provenance().parent_ids(1), b);
  EXPECT_EQ(stored.clip().provenance().operation(), "blend");
  EXPECT_EQ(stored.clip().provenance().parameters().at("cut_a"), "6");
  EXPECT_EQ(stored.clip().size_bytes(), static_cast<std::int64_t>(resp.bvh().size()));
}

TEST_F(ServiceTest, BlendPlainCutReturnsAndStoresTheEnginesPlainCut) {
  const std::string a = MustUpload("chain_walk.bvh");
  const std::string b = MustUpload("chain_sway.bvh");
  auto request = [&](bool plain_cut) {
    v1::BlendRequest req;
    req.set_clip_a_id(a);
    req.set_clip_b_id(b);
    req.set_cut_a(6);
    req.set_cut_b(4);
    req.set_before(2);
    req.set_after(3);
    req.set_plain_cut(plain_cut);
    return req;
  };
  grpc::ClientContext blend_ctx, cut_ctx;
  v1::BlendResponse blended, cut;
  ASSERT_TRUE(stub_->Blend(&blend_ctx, request(false), &blended).ok());
  grpc::Status st = stub_->Blend(&cut_ctx, request(true), &cut);
  ASSERT_TRUE(st.ok()) << st.error_message();
  // The engine's plain cut of the same clips and options, written as the server writes it.
  auto clip_a = ReadBvh(Fixture("chain_walk.bvh"));
  auto clip_b = ReadBvh(Fixture("chain_sway.bvh"));
  ASSERT_TRUE(clip_a.ok() && clip_b.ok());
  BlendOptions options;
  options.cut_a = 6;
  options.cut_b = 4;
  options.before = 2;
  options.after = 3;
  auto engine_cut = PlainCut(*clip_a, *clip_b, options);
  ASSERT_TRUE(engine_cut.ok()) << engine_cut.status().ToString();
  EXPECT_EQ(cut.bvh(), WriteBvh(*engine_cut));
  EXPECT_NE(cut.bvh(), blended.bvh());
  EXPECT_EQ(cut.frames(), 6 + (12 - 4));
  // Everything but the clip is the blend's report.
  EXPECT_EQ(cut.frames(), blended.frames());
  EXPECT_EQ(cut.t1(), blended.t1());
  EXPECT_EQ(cut.t2(), blended.t2());
  EXPECT_EQ(cut.quality().cut_peak(), blended.quality().cut_peak());
  EXPECT_EQ(cut.quality().blend_peak(), blended.quality().blend_peak());

  // Checked as a blend is: a window that does not fit is refused with plain_cut too.
  v1::BlendRequest too_wide = request(true);
  too_wide.set_before(7);
  grpc::ClientContext wide_ctx;
  v1::BlendResponse refused;
  st = stub_->Blend(&wide_ctx, too_wide, &refused);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("before"), std::string::npos) << st.error_message();

  // Stored: the plain cut, named cut(A,B), provenance "plain_cut" without a window.
  v1::BlendRequest store = request(true);
  store.set_store(true);
  grpc::ClientContext store_ctx;
  v1::BlendResponse stored;
  st = stub_->Blend(&store_ctx, store, &stored);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(stored.bvh(), cut.bvh());
  ASSERT_TRUE(stored.created());
  grpc::ClientContext get_ctx;
  v1::GetClipRequest g;
  g.set_id(stored.stored_clip_id());
  v1::GetClipResponse info;
  ASSERT_TRUE(stub_->GetClip(&get_ctx, g, &info).ok());
  EXPECT_EQ(info.clip().name(), "cut(chain_walk.bvh,chain_sway.bvh)");
  EXPECT_EQ(info.clip().frames(), cut.frames());
  EXPECT_EQ(info.clip().provenance().operation(), "plain_cut");
  EXPECT_EQ(info.clip().provenance().parameters().at("cut_b"), "4");
  EXPECT_EQ(info.clip().provenance().parameters().count("before"), 0u);
  EXPECT_EQ(ClipCount(), 3);
}

TEST_F(ServiceTest, BlendValidityMatrix) {
  const std::string a = MustUpload("chain_walk.bvh");
  const std::string other = MustUpload("two_joint_other.bvh");
  auto blend = [&](const std::string& x, const std::string& y, int cut_a, int cut_b) {
    v1::BlendRequest req;
    req.set_clip_a_id(x);
    req.set_clip_b_id(y);
    req.set_cut_a(cut_a);
    req.set_cut_b(cut_b);
    req.set_before(2);
    req.set_after(2);
    grpc::ClientContext ctx;
    v1::BlendResponse resp;
    return stub_->Blend(&ctx, req, &resp);
  };
  EXPECT_EQ(blend(a, other, 2, 1).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(blend(a, a, 1, 4).error_code(), grpc::StatusCode::INVALID_ARGUMENT);   // t1 < 0
  EXPECT_EQ(blend(a, a, 6, 11).error_code(), grpc::StatusCode::INVALID_ARGUMENT);  // past B
  EXPECT_EQ(blend(a, std::string(64, 'b'), 6, 4).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(blend("short", a, 6, 4).error_code(), grpc::StatusCode::NOT_FOUND);  // no such name
  EXPECT_EQ(blend("", a, 6, 4).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(ClipCount(), 2);
}

TEST_F(ServiceTest, DeleteRemovesTheClip) {
  const std::string id = MustUpload("chain_walk.bvh");
  grpc::ClientContext ctx;
  v1::DeleteClipRequest req;
  req.set_id(id);
  v1::DeleteClipResponse resp;
  ASSERT_TRUE(stub_->DeleteClip(&ctx, req, &resp).ok());
  EXPECT_EQ(ClipCount(), 0);
  grpc::ClientContext ctx2;
  EXPECT_EQ(stub_->DeleteClip(&ctx2, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest, StatsAndHealth) {
  MustUpload("chain_walk.bvh");
  MustUpload("two_joint_other.bvh");
  grpc::ClientContext ctx;
  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub_->GetStats(&ctx, {}, &stats).ok());
  EXPECT_EQ(stats.clips(), 2);
  EXPECT_EQ(stats.frames(), 12 + 4);
  EXPECT_EQ(stats.skeletons(), 2);
  EXPECT_GT(stats.database_bytes(), 0);
  EXPECT_GE(stats.uptime_seconds(), 0.0);
  EXPECT_EQ(stats.version(), MOTIONDB_VERSION);

  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (const char* service : {"", "motiondb.v1.MotionDb"}) {
    grpc::ClientContext hctx;
    grpc::health::v1::HealthCheckRequest hreq;
    hreq.set_service(service);
    grpc::health::v1::HealthCheckResponse hresp;
    ASSERT_TRUE(health->Check(&hctx, hreq, &hresp).ok()) << service;
    EXPECT_EQ(hresp.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
}

}  // namespace
}  // namespace motiondb::server
