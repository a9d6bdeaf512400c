// FindSimilar's answers from the candidate index's memory (search/clip_store.h, the feature
// rows of search/feature_file.h) equal the answers read from the database
// (config ann_clip_store false), through a real daemon with the index forced on
// (ann_min_clips 1) over real corpus clips: after the files of an index without them
// (derived), after uploads and deletes, after a restart from the persisted files (loaded, not
// derived), with a damaged store file and with an index of the previous format (both derived
// again).
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "engine/bvh_reader.h"
#include "engine/bvh_writer.h"
#include "search/ann_index.h"
#include "server/server.h"
#include "tests/test_support.h"

namespace motiondb::search {
namespace {

using server::Daemon;
using server::Log;
using server::ServerConfig;

namespace fs = std::filesystem;

class Running {
 public:
  // A daemon on `db` with the index forced on; answers from the database when !from_memory.
  Running(const std::string& db, bool from_memory) {
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.db = db;
    config.ann_min_clips = 1;
    config.ann_clip_store = from_memory;
    auto d = Daemon::Start(config, log_);
    EXPECT_TRUE(d.ok()) << d.status().ToString();
    if (!d.ok()) return;
    daemon_ = std::move(*d);
    stub_ = v1::MotionDb::NewStub(grpc::CreateChannel(
        "127.0.0.1:" + std::to_string(daemon_->port()), grpc::InsecureChannelCredentials()));
  }
  bool ok() const { return daemon_ != nullptr; }

  std::string Upload(const std::string& name, const std::string& bytes) {
    grpc::ClientContext ctx;
    v1::UploadClipResponse resp;
    auto w = stub_->UploadClip(&ctx, &resp);
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    (*m.mutable_header()->mutable_tags())["file"] = name;
    w->Write(m);
    for (std::size_t off = 0; off < bytes.size(); off += 1 << 20) {
      m.set_chunk(bytes.substr(off, 1 << 20));
      w->Write(m);
    }
    w->WritesDone();
    const grpc::Status st = w->Finish();
    EXPECT_TRUE(st.ok()) << name << ": " << st.error_message();
    return resp.id();
  }

  void Delete(const std::string& id) {
    grpc::ClientContext ctx;
    v1::DeleteClipRequest req;
    req.set_id(id);
    v1::DeleteClipResponse resp;
    EXPECT_TRUE(stub_->DeleteClip(&ctx, req, &resp).ok());
  }

  // Retries while the index loads (UNAVAILABLE), for up to 10 minutes (sanitizer builds).
  v1::FindSimilarResponse Similar(const std::string& id, v1::SimilarOrder order,
                                  v1::SimilarityRule rule) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(10);
    for (;;) {
      grpc::ClientContext ctx;
      v1::FindSimilarRequest req;
      req.set_clip_id(id);
      req.set_limit(10);
      req.set_order(order);
      req.set_rule(rule);
      v1::FindSimilarResponse resp;
      const grpc::Status st = stub_->FindSimilar(&ctx, req, &resp);
      if (st.error_code() == grpc::StatusCode::UNAVAILABLE &&
          std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      EXPECT_TRUE(st.ok()) << st.error_message();
      return resp;
    }
  }

  void Stop() { daemon_.reset(); }  // graceful: the changed index is saved

 private:
  Log log_{
      std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>()),
      false};
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

// Every query's answer, both orders, the joints rule; the cardinality rule on a few.
std::vector<v1::FindSimilarResponse> Answers(Running& d, const std::vector<std::string>& ids) {
  std::vector<v1::FindSimilarResponse> out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (auto order : {v1::SIMILAR_ORDER_VERDICT_FIRST, v1::SIMILAR_ORDER_DISTANCE}) {
      out.push_back(d.Similar(ids[i], order, v1::SIMILARITY_RULE_JOINTS));
    }
    if (i % 5 == 0) {
      out.push_back(
          d.Similar(ids[i], v1::SIMILAR_ORDER_VERDICT_FIRST, v1::SIMILARITY_RULE_CARDINALITY));
    }
  }
  return out;
}

void ExpectEqualAnswers(const std::vector<v1::FindSimilarResponse>& got,
                        const std::vector<v1::FindSimilarResponse>& want, const char* when) {
  ASSERT_EQ(got.size(), want.size()) << when;
  int differ = 0, results = 0, similar = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    results += want[i].results_size();
    for (const auto& r : want[i].results()) similar += r.similar() ? 1 : 0;
    if (!google::protobuf::util::MessageDifferencer::Equals(got[i], want[i])) {
      ++differ;
      ADD_FAILURE() << when << ": answer " << i << " differs\n got: " << got[i].DebugString()
                    << "\nwant: " << want[i].DebugString();
      if (differ > 3) return;
    }
  }
  EXPECT_GT(results, static_cast<int>(5 * got.size()));  // real answers, not empty ones
  EXPECT_GT(similar, 0) << when;                         // verdicts of both kinds compared
}

TEST(ClipStoreTest, AnswersFromMemoryEqualTheDatabaseReadOnes) {
  MOTIONDB_REQUIRE_CORPUS();
  const fs::path dir =
      fs::temp_directory_path() / ("motiondb_ann_answer_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = (dir / "db.sqlite").string();
  const std::string base = AnnIndex::BasePath(db, SignatureSettings{});

  // Every 3rd corpus file under 1 MB (every rig: CMU, Mixamo, Bandai, iClone, GAMES-105).
  std::vector<fs::path> files;
  const auto all = testing::CorpusFiles();
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i % 3 == 0 && fs::file_size(all[i]) < (1u << 20)) files.push_back(all[i]);
  }
  ASSERT_GE(files.size(), 25u);
  std::vector<std::string> ids;
  std::vector<v1::FindSimilarResponse> want;
  {
    // 1. Answers read from the database; the index files are saved without a clip store.
    Running d(db, false);
    ASSERT_TRUE(d.ok());
    for (const fs::path& f : files)
      ids.push_back(d.Upload(f.filename().string(), testing::ReadFile(f)));
    want = Answers(d, ids);
    d.Stop();
  }
  ASSERT_TRUE(fs::exists(base + ".meta"));
  EXPECT_FALSE(fs::exists(base + ".store"));
  EXPECT_FALSE(fs::exists(base + ".features"));
  {
    // 2. From memory: the store and feature rows derived from the database at load.
    Running d(db, true);
    ASSERT_TRUE(d.ok());
    ExpectEqualAnswers(Answers(d, ids), want, "derived from the database");
    // Uploads (trimmed copies, caught up from the log) and deletes.
    for (std::size_t i = 0; i < 3; ++i) {
      auto clip = ReadBvhFile(files[i]);
      ASSERT_TRUE(clip.ok());
      Clip trimmed = clip->Copy();
      const int cut = clip->motion.frames / 10;
      trimmed.motion.frames = clip->motion.frames - 2 * cut;
      const auto row = static_cast<std::ptrdiff_t>(clip->motion.channels);
      trimmed.motion.values.assign(clip->motion.values.begin() + cut * row,
                                   clip->motion.values.begin() + (clip->motion.frames - cut) * row);
      ids.push_back(d.Upload("trimmed-" + files[i].filename().string(), WriteBvh(trimmed)));
    }
    d.Delete(ids[4]);
    d.Delete(ids[7]);
    ids.erase(ids.begin() + 7);
    ids.erase(ids.begin() + 4);
    want = Answers(d, ids);
    d.Stop();
  }
  ASSERT_TRUE(fs::exists(base + ".store"));
  ASSERT_TRUE(fs::exists(base + ".paper"));
  ASSERT_TRUE(fs::exists(base + ".features"));
  {
    // 3. The same state read from the database.
    Running d(db, false);
    ASSERT_TRUE(d.ok());
    ExpectEqualAnswers(Answers(d, ids), want, "after uploads and deletes, database-read");
  }
  const auto store_time = fs::last_write_time(base + ".store");
  const auto store_size = fs::file_size(base + ".store");
  {
    // 4. Restart from the persisted files: loaded (the store file is not rewritten).
    Running d(db, true);
    ASSERT_TRUE(d.ok());
    ExpectEqualAnswers(Answers(d, ids), want, "loaded from the files");
  }
  EXPECT_EQ(fs::last_write_time(base + ".store"), store_time);
  {
    // 5. A damaged store file: refused, derived again, saved anew.
    fs::resize_file(base + ".store", store_size - 1);
    Running d(db, true);
    ASSERT_TRUE(d.ok());
    ExpectEqualAnswers(Answers(d, ids), want, "damaged store file");
  }
  // Rewritten (without the entries and names of the clips deleted before).
  EXPECT_NE(fs::file_size(base + ".store"), store_size - 1);
  EXPECT_NE(fs::last_write_time(base + ".store"), store_time);
  {
    // 6. A format-2 meta (no token, no store/paper/feature files): the
    // graph and codes are used, the rest derived.
    std::ifstream in(base + ".meta", std::ios::binary);
    std::string meta((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    std::uint32_t key_size = 0;
    std::memcpy(&key_size, meta.data() + 8, 4);
    const std::size_t token_at = 12 + key_size + 8;  // after magic, format, key, seq
    meta.erase(token_at, 8);
    const std::uint32_t format2 = 2;
    std::memcpy(meta.data() + 4, &format2, 4);
    std::ofstream(base + ".meta", std::ios::binary | std::ios::trunc) << meta;
    fs::remove(base + ".store");
    fs::remove(base + ".features");
    // A feature file a killed daemon left under its temporary name is removed, not kept.
    std::ofstream(base + ".features.build-00000000deadbeef") << "left by a killed build";
    Running d(db, true);
    ASSERT_TRUE(d.ok());
    ExpectEqualAnswers(Answers(d, ids), want, "format-2 index files");
  }
  EXPECT_TRUE(fs::exists(base + ".store"));
  EXPECT_TRUE(fs::exists(base + ".features"));
  EXPECT_FALSE(fs::exists(base + ".features.build-00000000deadbeef"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace motiondb::search
