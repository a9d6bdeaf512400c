// Issue #5 "Bad requests, not just bad files": a matrix of malformed requests against a real
// motiondbd holding real corpus clips. Every case names the exact gRPC code and a substring of
// the message; after the matrix the server still answers and nothing was stored.
#include <sqlite3.h>

#include <algorithm>
#include <climits>
#include <functional>
#include <regex>
#include <thread>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

using Clock = std::chrono::steady_clock;

struct Case {
  std::string name;
  grpc::StatusCode code;
  std::string message;  // substring of the error message
  std::function<grpc::Status()> call;
};

class BadRequest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (CorpusDir().empty())
      MOTIONDB_SKIP_MISSING("shared corpus not found; this test needs real clips");
    ASSERT_TRUE(daemon_.Start());
    rpc_ = std::make_unique<Rpc>(daemon_.address());
    a_text_ = ReadFile(CorpusDir() / "labelled/bandai-namco-1/dataset-1_bow_active_001.bvh");
    // The same skeleton at another frame rate: Frame Time edited from 0.0333333 to 0.0166667.
    std::string fast = a_text_;
    const auto at = fast.find("Frame Time:");
    ASSERT_NE(at, std::string::npos);
    fast.replace(at, fast.find('\n', at) - at, "Frame Time: 0.0166667");
    a_ = Put("bow_active.bvh", a_text_);
    fast_ = Put("bow_active_60fps.bvh", fast);
    other_ = Put("cmu_walk.bvh", ReadFile(CorpusDir() / "variety/cmu_iclone_002_01_walk.bvh"));
    ASSERT_EQ(rpc_->ClipCount(), 3);
  }

  std::string Put(const std::string& name, const std::string& bytes) {
    v1::UploadClipResponse r;
    const grpc::Status s = rpc_->Upload(name, bytes, &r);
    EXPECT_TRUE(s.ok()) << name << ": " << Describe(s);
    return r.id();
  }

  grpc::Status Blend(const std::function<void(v1::BlendRequest&)>& edit) {
    v1::BlendRequest req;
    req.set_clip_a_id(a_);
    req.set_clip_b_id(a_);
    req.set_cut_a(60);
    req.set_cut_b(30);
    req.set_omit_bvh(true);
    edit(req);
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::BlendResponse resp;
    return rpc_->stub().Blend(&ctx, req, &resp);
  }

  grpc::Status Similar(const std::function<void(v1::FindSimilarRequest&)>& edit) {
    v1::FindSimilarRequest req;
    req.set_clip_id(a_);
    edit(req);
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::FindSimilarResponse resp;
    return rpc_->stub().FindSimilar(&ctx, req, &resp);
  }

  grpc::Status List(const std::function<void(v1::ListClipsRequest&)>& edit,
                    v1::ListClipsResponse* out = nullptr) {
    v1::ListClipsRequest req;
    edit(req);
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::ListClipsResponse resp;
    return rpc_->stub().ListClips(&ctx, req, out ? out : &resp);
  }

  // Sends the given messages as an UploadClip stream, in order.
  grpc::Status UploadStream(const std::vector<v1::UploadClipRequest>& messages) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::UploadClipResponse resp;
    auto writer = rpc_->stub().UploadClip(&ctx, &resp);
    for (const auto& m : messages) {
      if (!writer->Write(m)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  }

  static v1::UploadClipRequest Header(const std::string& name) {
    v1::UploadClipRequest m;
    m.mutable_header()->set_name(name);
    return m;
  }
  static v1::UploadClipRequest Chunk(const std::string& bytes) {
    v1::UploadClipRequest m;
    m.set_chunk(bytes);
    return m;
  }

  void Run(const std::vector<Case>& cases) {
    for (const Case& c : cases) {
      SCOPED_TRACE(c.name);
      const grpc::Status s = c.call();
      EXPECT_EQ(s.error_code(), c.code) << c.name << " -> " << Describe(s);
      EXPECT_NE(s.error_message().find(c.message), std::string::npos)
          << c.name << " -> " << Describe(s) << "\nexpected to contain: " << c.message;
    }
  }

  TempDir dir_{"bad_request"};
  Daemon daemon_{dir_.path() / "db.sqlite", dir_.path() / "daemon.log"};
  std::unique_ptr<Rpc> rpc_;
  std::string a_text_, a_, fast_, other_;
};

const std::string kUnknownId(64, 'a');

TEST_F(BadRequest, BlendMatrix) {
  using C = grpc::StatusCode;
  // bow_active has 128 frames (0..127).
  Run({
      {"valid baseline", C::OK, "", [&] { return Blend([](auto&) {}); }},
      {"cut_a past the end", C::INVALID_ARGUMENT,
       "cut_a must be in [0, 127] (A has 128 frames), got 128",
       [&] { return Blend([](auto& r) { r.set_cut_a(128); }); }},
      {"cut_a negative", C::INVALID_ARGUMENT, "cut_a must be in [0, 127]",
       [&] { return Blend([](auto& r) { r.set_cut_a(-1); }); }},
      {"cut_a INT_MAX", C::INVALID_ARGUMENT, "got 2147483647",
       [&] { return Blend([](auto& r) { r.set_cut_a(INT_MAX); }); }},
      {"cut_b past the end", C::INVALID_ARGUMENT,
       "cut_b must be in [0, 127] (B has 128 frames), got 500",
       [&] { return Blend([](auto& r) { r.set_cut_b(500); }); }},
      {"cut_b negative", C::INVALID_ARGUMENT, "cut_b must be in [0, 127]",
       [&] { return Blend([](auto& r) { r.set_cut_b(INT_MIN); }); }},
      {"before negative", C::INVALID_ARGUMENT, "before must be >= 1, got -3",
       [&] { return Blend([](auto& r) { r.set_before(-3); }); }},
      {"after negative", C::INVALID_ARGUMENT, "after must be >= 1, got -1",
       [&] { return Blend([](auto& r) { r.set_after(-1); }); }},
      {"window before larger than A's frames before the cut", C::INVALID_ARGUMENT,
       "before must be in [1, cut_a = 60] so that t1 = cut_a - before >= 0, got 61",
       [&] { return Blend([](auto& r) { r.set_before(61); }); }},
      {"window before larger than the clip", C::INVALID_ARGUMENT, "got 1000",
       [&] { return Blend([](auto& r) { r.set_before(1000); }); }},
      {"window 0 means the default 10, which does not fit before cut_a 5", C::INVALID_ARGUMENT,
       "before = 0 asks for the default, 10",
       [&] { return Blend([](auto& r) { r.set_cut_a(5); }); }},
      {"window after past B's end", C::INVALID_ARGUMENT,
       "cut_b + after must be a frame of B: cut_b 120 + after 10 > 127",
       [&] {
         return Blend([](auto& r) {
           r.set_cut_b(120);
           r.set_after(10);
         });
       }},
      {"window after larger than the clip", C::INVALID_ARGUMENT,
       "after must be in [1, 127] for B's 128 frames",
       [&] {
         return Blend([](auto& r) {
           r.set_cut_b(0);
           r.set_after(INT_MAX);
         });
       }},
      {"different skeletons", C::FAILED_PRECONDITION, "clips differ: joint count 22 vs",
       [&] {
         return Blend([&](auto& r) {
           r.set_clip_b_id(other_);
           r.set_cut_b(10);
         });
       }},
      {"different frame rates", C::FAILED_PRECONDITION, "clips differ: frame time",
       [&] { return Blend([&](auto& r) { r.set_clip_b_id(fast_); }); }},
      {"unknown clip A", C::NOT_FOUND, "clip_a: no clip with id " + kUnknownId,
       [&] { return Blend([&](auto& r) { r.set_clip_a_id(kUnknownId); }); }},
      {"unknown clip B", C::NOT_FOUND, "clip_b: no clip with id " + kUnknownId,
       [&] { return Blend([&](auto& r) { r.set_clip_b_id(kUnknownId); }); }},
      {"empty clip A handle", C::INVALID_ARGUMENT, "clip_a_id: a clip handle is required",
       [&] { return Blend([](auto& r) { r.set_clip_a_id(""); }); }},
      {"clip B handle naming nothing", C::NOT_FOUND,
       "clip_b_id: no clip has the name or id prefix \"GGGG",
       [&] { return Blend([&](auto& r) { r.set_clip_b_id(std::string(64, 'G')); }); }},
      {"store with a NUL in the name", C::INVALID_ARGUMENT,
       "clip name must be 1-1024 bytes without NUL",
       [&] {
         return Blend([](auto& r) {
           r.set_store(true);
           r.set_store_name(std::string("a\0b", 3));
         });
       }},
  });
  EXPECT_EQ(rpc_->ClipCount(), 3) << "a refused blend stored something";
}

TEST_F(BadRequest, SimilarListGetDeleteDownloadMatrix) {
  using C = grpc::StatusCode;
  v1::ListClipsResponse first;
  ASSERT_TRUE(List([](auto& r) { r.set_page_size(1); }, &first).ok());
  const std::string token = first.next_page_token();
  ASSERT_FALSE(token.empty());
  std::string tampered = token;
  tampered[tampered.size() / 2] = tampered[tampered.size() / 2] == '0' ? '1' : '0';
  Run({
      {"similar: neither clip_id nor bvh", C::INVALID_ARGUMENT, "set clip_id or bvh",
       [&] { return Similar([](auto& r) { r.clear_clip_id(); }); }},
      {"similar: unknown id", C::NOT_FOUND, "no clip with id " + kUnknownId,
       [&] { return Similar([](auto& r) { r.set_clip_id(kUnknownId); }); }},
      {"similar: empty id", C::INVALID_ARGUMENT, "clip_id: a clip handle is required",
       [&] { return Similar([](auto& r) { r.set_clip_id(""); }); }},
      {"similar: limit huge", C::INVALID_ARGUMENT, "limit must be 1..1000",
       [&] { return Similar([](auto& r) { r.set_limit(INT_MAX); }); }},
      {"similar: limit negative", C::INVALID_ARGUMENT, "limit must be 1..1000",
       [&] { return Similar([](auto& r) { r.set_limit(-1); }); }},
      {"similar: unknown energy mode", C::INVALID_ARGUMENT,
       "settings.energy_mode: unknown value 99",
       [&] {
         return Similar([](auto& r) {
           r.mutable_settings()->set_energy_mode(static_cast<v1::EnergyMode>(99));
         });
       }},
      {"similar: unknown normalization", C::INVALID_ARGUMENT,
       "settings.normalization: unknown value -4",
       [&] {
         return Similar([](auto& r) {
           r.mutable_settings()->set_normalization(static_cast<v1::Normalization>(-4));
         });
       }},
      {"similar: clusters out of range", C::INVALID_ARGUMENT,
       "settings.clusters: must be 0 (automatic) to 64, got 65",
       [&] { return Similar([](auto& r) { r.mutable_settings()->set_clusters(65); }); }},
      {"similar: negative clusters", C::INVALID_ARGUMENT, "got -1",
       [&] { return Similar([](auto& r) { r.mutable_settings()->set_clusters(-1); }); }},
      {"similar: unknown rule", C::INVALID_ARGUMENT, "rule: unknown value 7",
       [&] { return Similar([](auto& r) { r.set_rule(static_cast<v1::SimilarityRule>(7)); }); }},
      {"similar: unknown order", C::INVALID_ARGUMENT,
       "order must be UNSPECIFIED, DISTANCE or VERDICT_FIRST",
       [&] { return Similar([](auto& r) { r.set_order(static_cast<v1::SimilarOrder>(5)); }); }},
      {"similar: bvh query that is not BVH", C::INVALID_ARGUMENT,
       "1:1: expected 'HIERARCHY', found 'hello'",
       [&] { return Similar([](auto& r) { r.set_bvh("hello world"); }); }},
      {"list: page token never issued", C::INVALID_ARGUMENT,
       "page token was not issued by this server for this query",
       [&] { return List([](auto& r) { r.set_page_token("not-a-token"); }); }},
      {"list: page token of plausible shape never issued", C::INVALID_ARGUMENT,
       "page token was not issued by this server",
       [&] { return List([](auto& r) { r.set_page_token(std::string(120, 'a')); }); }},
      {"list: tampered page token", C::INVALID_ARGUMENT, "page token was not issued by this server",
       [&] { return List([&](auto& r) { r.set_page_token(tampered); }); }},
      {"list: token reused with another filter", C::INVALID_ARGUMENT,
       "page token was issued for a different filter",
       [&] {
         return List([&](auto& r) {
           r.set_page_token(token);
           r.set_name_prefix("bow");
         });
       }},
      {"list: genuine token", C::OK, "",
       [&] {
         return List([&](auto& r) {
           r.set_page_token(token);
           r.set_page_size(1);
         });
       }},
      {"list: negative page size", C::INVALID_ARGUMENT, "page_size must be >= 0",
       [&] { return List([](auto& r) { r.set_page_size(-1); }); }},
      {"list: bad tag key", C::INVALID_ARGUMENT, "must be 1-64 characters",
       [&] { return List([](auto& r) { (*r.mutable_tags())["bad key!"] = "x"; }); }},
      {"get: unknown id", C::NOT_FOUND, "no clip with id " + kUnknownId,
       [&] {
         grpc::ClientContext ctx;
         v1::GetClipRequest req;
         req.set_id(kUnknownId);
         v1::GetClipResponse resp;
         return rpc_->stub().GetClip(&ctx, req, &resp);
       }},
      {"get: empty id", C::INVALID_ARGUMENT, "id: a clip handle is required",
       [&] {
         grpc::ClientContext ctx;
         v1::GetClipRequest req;
         v1::GetClipResponse resp;
         return rpc_->stub().GetClip(&ctx, req, &resp);
       }},
      {"delete: unknown id", C::NOT_FOUND, "no clip with id " + kUnknownId,
       [&] {
         grpc::ClientContext ctx;
         v1::DeleteClipRequest req;
         req.set_id(kUnknownId);
         v1::DeleteClipResponse resp;
         return rpc_->stub().DeleteClip(&ctx, req, &resp);
       }},
      {"delete: uppercase unknown id (read as lower case)", C::NOT_FOUND,
       "no clip with id " + std::string(64, 'a'),
       [&] {
         grpc::ClientContext ctx;
         v1::DeleteClipRequest req;
         req.set_id(std::string(64, 'A'));
         v1::DeleteClipResponse resp;
         return rpc_->stub().DeleteClip(&ctx, req, &resp);
       }},
      {"download: unknown id", C::NOT_FOUND, "no clip with id " + kUnknownId,
       [&] {
         std::string bytes;
         return rpc_->Download(kUnknownId, &bytes);
       }},
      {"download: negative chunk size", C::INVALID_ARGUMENT, "chunk_bytes must be >= 0",
       [&] {
         grpc::ClientContext ctx;
         v1::DownloadClipRequest req;
         req.set_id(a_);
         req.set_chunk_bytes(-1);
         auto reader = rpc_->stub().DownloadClip(&ctx, req);
         v1::DownloadClipResponse msg;
         while (reader->Read(&msg)) {
         }
         return reader->Finish();
       }},
  });
  // A huge page size is coerced to the maximum (AIP-158), not refused.
  v1::ListClipsResponse all;
  ASSERT_TRUE(List([](auto& r) { r.set_page_size(INT_MAX); }, &all).ok());
  EXPECT_EQ(all.clips_size(), 3);
  // A token from another database (another secret) is refused too.
  TempDir other_dir("bad_request_other");
  Daemon other(other_dir.path() / "db.sqlite", other_dir.path() / "daemon.log");
  ASSERT_TRUE(other.Start());
  {
    Rpc o(other.address());
    grpc::ClientContext ctx;
    v1::ListClipsRequest req;
    req.set_page_token(token);
    v1::ListClipsResponse resp;
    const grpc::Status s = o.stub().ListClips(&ctx, req, &resp);
    EXPECT_EQ(s.error_code(), C::INVALID_ARGUMENT) << Describe(s);
    EXPECT_NE(s.error_message().find("page token was not issued by this server"),
              std::string::npos);
  }
  EXPECT_EQ(other.Stop(), 0);
  EXPECT_EQ(rpc_->ClipCount(), 3);
}

TEST_F(BadRequest, UploadStreamMatrix) {
  using C = grpc::StatusCode;
  Run({
      {"empty stream", C::INVALID_ARGUMENT, "empty stream: expected a header first",
       [&] { return UploadStream({}); }},
      {"chunk before the header", C::INVALID_ARGUMENT, "the first message must be a header",
       [&] {
         return UploadStream({Chunk(a_text_), Header("x.bvh")});
       }},
      {"two headers", C::INVALID_ARGUMENT,
       "only chunks may follow the header (got a second header)",
       [&] {
         return UploadStream({Header("x.bvh"), Chunk(a_text_.substr(0, 100)), Header("y.bvh")});
       }},
      {"two headers in a row", C::INVALID_ARGUMENT, "got a second header",
       [&] {
         return UploadStream({Header("x.bvh"), Header("y.bvh")});
       }},
      {"header only", C::INVALID_ARGUMENT, "no clip bytes after the header",
       [&] { return UploadStream({Header("x.bvh")}); }},
      {"a message with neither header nor chunk first", C::INVALID_ARGUMENT,
       "the first message has neither a header nor a chunk",
       [&] { return UploadStream({v1::UploadClipRequest()}); }},
      {"a message with neither header nor chunk after the header", C::INVALID_ARGUMENT,
       "a message with neither a header nor a chunk",
       [&] {
         return UploadStream(
             {Header("x.bvh"), Chunk(a_text_.substr(0, 100)), v1::UploadClipRequest()});
       }},
      {"empty name", C::INVALID_ARGUMENT, "clip name must be 1-1024 bytes",
       [&] {
         return UploadStream({Header(""), Chunk(BvhVariant(a_text_, 1))});
       }},
      {"name of 2000 bytes", C::INVALID_ARGUMENT, "clip name must be 1-1024 bytes",
       [&] {
         return UploadStream({Header(std::string(2000, 'n')), Chunk(BvhVariant(a_text_, 1))});
       }},
      {"unknown settings enum", C::INVALID_ARGUMENT, "settings.energy_mode: unknown value 42",
       [&] {
         auto h = Header("x.bvh");
         h.mutable_header()->mutable_settings()->set_energy_mode(static_cast<v1::EnergyMode>(42));
         return UploadStream({h, Chunk(BvhVariant(a_text_, 1))});
       }},
      {"a clip cut off in the middle of the motion", C::INVALID_ARGUMENT,
       "Frames: says 128 but the data has",
       [&] {
         const std::string half = a_text_.substr(0, a_text_.rfind('\n', a_text_.size() / 2) + 1);
         return UploadStream({Header("cut.bvh"), Chunk(half)});
       }},
  });
  EXPECT_EQ(rpc_->ClipCount(), 3);
}

TEST_F(BadRequest, ShortDeadlineIsDeadlineExceededAndTheServerCarriesOn) {
  // A 52 MB upload cannot finish in 50 ms; FindSimilar with a deadline already past.
  std::string big = a_text_;
  const std::string rows = big.substr(big.find('\n', big.find("Frame Time:")) + 1);
  while (big.size() < (52u << 20)) big += rows;
  const auto t0 = Clock::now();
  const grpc::Status up = rpc_->Upload("slow.bvh", big, nullptr, std::chrono::milliseconds(50));
  const double up_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  EXPECT_EQ(up.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << Describe(up);
  EXPECT_NE(up.error_message().find("eadline"), std::string::npos) << Describe(up);
  EXPECT_LT(up_ms, 5000.0);

  grpc::ClientContext ctx;
  // Already past: gRPC keeps deadlines in whole milliseconds, so "now + 1 us" rounds up to a
  // millisecond in which a small library's FindSimilar can finish.
  ctx.set_deadline(std::chrono::system_clock::now() - std::chrono::seconds(1));
  v1::FindSimilarRequest req;
  req.set_clip_id(a_);
  v1::FindSimilarResponse resp;
  const grpc::Status sim = rpc_->stub().FindSimilar(&ctx, req, &resp);
  EXPECT_EQ(sim.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << Describe(sim);

  // Nothing stored; the server answers at once and a normal call succeeds.
  EXPECT_TRUE(daemon_.Serving());
  EXPECT_EQ(rpc_->ClipCount(), 3);
  EXPECT_TRUE(Similar([](auto&) {}).ok());
  EXPECT_EQ(daemon_.Stop(), 0);
}

// ListClips' tag filters are capped at the most tags a clip can have (64): 990 filters once
// reached SQLite's expression depth and came back INTERNAL. On this run's backend (SQLite, or
// PostgreSQL under scripts/with-postgres.sh).
TEST_F(BadRequest, ListClipsTagFilterCapIsInvalidArgument) {
  for (int n : {64, 65, 990, 5000}) {
    v1::ListClipsResponse resp;
    const grpc::Status s = List(
        [n](auto& r) {
          for (int i = 0; i < n; ++i) (*r.mutable_tags())["k" + std::to_string(i)] = "v";
        },
        &resp);
    if (n <= 64) {
      EXPECT_TRUE(s.ok()) << n << ": " << Describe(s);
      EXPECT_EQ(resp.clips_size(), 0);
    } else {
      EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << n << ": " << Describe(s);
      EXPECT_NE(s.error_message().find("at most 64 tag filters"), std::string::npos) << Describe(s);
    }
  }
  EXPECT_EQ(daemon_.LogText().find("code=INTERNAL"), std::string::npos);
}

// How many call lines of the daemon's log have this method and code.
int LoggedCalls(const std::string& log, const std::string& method, const std::string& code) {
  const std::regex re("method=" + method + " code=" + code + "\\b");
  return static_cast<int>(
      std::distance(std::sregex_iterator(log.begin(), log.end(), re), std::sregex_iterator()));
}

// Holds the library's write lock from outside the daemon, as another writer would (a second
// process on the SQLite file, a replica on the PostgreSQL database), until Release(): a write
// the daemon starts meanwhile waits for it (SQLite's busy timeout, PostgreSQL's lock queue).
class WriteLockHolder {
 public:
  WriteLockHolder(const Daemon& daemon, const fs::path& scratch, std::chrono::milliseconds hold)
      : db_(daemon.db()) {
    if (daemon.on_postgres()) {
      // SHARE ROW EXCLUSIVE lets the daemon read clips but not insert one.
      const std::string sql =
          "BEGIN; LOCK TABLE clips IN SHARE ROW EXCLUSIVE MODE; SELECT pg_sleep(" +
          std::to_string(hold.count() / 1000.0) + "); COMMIT;";
      psql_ = std::thread([this, sql] { psql_exit_ = Psql(db_, sql); });
      const auto until = Clock::now() + std::chrono::seconds(10);
      while (Clock::now() < until && !held_) {
        held_ = PsqlQuery(db_, kHeld, scratch).find('1') == 0;
        if (!held_) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      return;
    }
    release_at_ = Clock::now() + hold;
    if (sqlite3_open_v2(db_.c_str(), &sqlite_, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK) {
      held_ = sqlite3_exec(sqlite_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) == SQLITE_OK;
    }
  }
  ~WriteLockHolder() { Release(); }

  bool held() const { return held_; }
  // Waits out the hold and lets the lock go (nothing was written under it).
  void Release() {
    if (psql_.joinable()) {
      psql_.join();
      EXPECT_EQ(psql_exit_, 0) << "psql holding the lock failed";
    }
    if (sqlite_ != nullptr) {
      std::this_thread::sleep_until(release_at_);
      sqlite3_exec(sqlite_, "ROLLBACK", nullptr, nullptr, nullptr);
      sqlite3_close(sqlite_);
      sqlite_ = nullptr;
    }
  }

 private:
  static constexpr const char* kHeld =
      "SELECT count(*) FROM pg_locks WHERE relation = 'clips'::regclass AND "
      "mode = 'ShareRowExclusiveLock' AND granted";
  std::string db_;
  bool held_ = false;
  std::thread psql_;
  int psql_exit_ = -1;
  sqlite3* sqlite_ = nullptr;
  Clock::time_point release_at_;
};

// The bytes of `text` with another Frame Time, so it is another clip (another id).
std::string WithFrameTime(std::string text, const std::string& frame_time) {
  const std::size_t at = text.find("Frame Time:");
  text.replace(at, text.find('\n', at) - at, "Frame Time: " + frame_time);
  return text;
}

// The end of a daemon log, for a failure message.
std::string Tail(const std::string& log) {
  return log.substr(log.size() > 3000 ? log.size() - 3000 : 0);
}

int DeadlineLines(const std::string& log) {
  return LoggedCalls(log, "UploadClip", "DEADLINE_EXCEEDED") +
         LoggedCalls(log, "UploadClip", "CANCELLED");
}

// A stream cut by its deadline is logged as DEADLINE_EXCEEDED (or CANCELLED), never as
// "INVALID_ARGUMENT: empty stream"; an upload whose deadline passes after its bytes were read
// (while it is parsed and analyzed, or while it is written) is not stored and not logged OK.
TEST_F(BadRequest, DeadlineCutStreamsAreLoggedAsSuchAndNeverCommit) {
  {
    // A header-less stream left open past its deadline.
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::milliseconds(300));
    v1::UploadClipResponse resp;
    auto writer = rpc_->stub().UploadClip(&ctx, &resp);
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  const int ok_before = LoggedCalls(daemon_.LogText(), "UploadClip", "OK");
  {
    // The deadline passes while the clip is written: another writer holds the library's write
    // lock past the deadline, so the daemon's write goes on after it and reaches its COMMIT
    // late. It must roll back (without the check before the COMMIT it stored and logged OK).
    const int cut_before = DeadlineLines(daemon_.LogText());
    WriteLockHolder lock(daemon_, dir_.path(), std::chrono::milliseconds(2000));
    ASSERT_TRUE(lock.held());
    const grpc::Status up = rpc_->Upload("locked.bvh", WithFrameTime(a_text_, "0.0333332"), nullptr,
                                         std::chrono::milliseconds(800));
    EXPECT_EQ(up.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << Describe(up);
    lock.Release();
    const auto until = Clock::now() + std::chrono::seconds(20);
    std::string log = daemon_.LogText();
    while (Clock::now() < until && DeadlineLines(log) == cut_before &&
           LoggedCalls(log, "UploadClip", "OK") == ok_before) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      log = daemon_.LogText();
    }
    EXPECT_EQ(DeadlineLines(log), cut_before + 1) << Tail(log);
    EXPECT_EQ(LoggedCalls(log, "UploadClip", "OK"), ok_before) << Tail(log);
    EXPECT_EQ(rpc_->ClipCount(), 3);
  }
  // A 24 MB clip with deadlines that pass while it is sent, parsed or analyzed: a quarter and
  // a third of the time the same upload takes without a deadline (the faster of two measured
  // uploads after a first one, which also grows the daemon's heap: one slow measurement, the
  // machine busy with something else, would otherwise give deadlines the upload can meet).
  std::string big = a_text_;
  const std::string rows = big.substr(big.find('\n', big.find("Frame Time:")) + 1);
  int frames = 128;
  while (big.size() < (24u << 20)) {
    big += rows;
    frames += 128;
  }
  const std::size_t at = big.find("Frames:");
  big.replace(at, big.find('\n', at) - at, "Frames: " + std::to_string(frames));
  const grpc::Status first = rpc_->Upload("big.bvh", big);
  ASSERT_TRUE(first.ok()) << Describe(first);
  auto took = std::chrono::milliseconds::max();
  for (const char* frame_time : {"0.0333339", "0.0333338"}) {
    const auto t0 = Clock::now();
    const grpc::Status whole =
        rpc_->Upload(std::string("big-") + frame_time + ".bvh", WithFrameTime(big, frame_time));
    took = std::min(took, std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0));
    ASSERT_TRUE(whole.ok()) << Describe(whole);
  }
  const int cut_before = DeadlineLines(daemon_.LogText());
  for (int part : {4, 3}) {
    // With its size said, as the shipped clients do: a stream its deadline cuts short is then
    // told from a whole one even before the server notices the cut.
    const std::string text = WithFrameTime(big, "0.0333330" + std::to_string(part));
    const grpc::Status up = rpc_->Upload("late.bvh", text, nullptr, took / part, 1 << 20,
                                         static_cast<std::int64_t>(text.size()));
    EXPECT_EQ(up.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << "1/" << part << " of " << took.count() << " ms: " << Describe(up);
  }
  // The server goes on with a cut upload until it next looks at the call (after the parse and
  // analysis, or right before its COMMIT) and logs it then: wait for both lines (or a late OK),
  // after which neither can still commit.
  std::string log = daemon_.LogText();
  for (const auto until = Clock::now() + std::chrono::seconds(30);
       Clock::now() < until && DeadlineLines(log) < cut_before + 2 &&
       LoggedCalls(log, "UploadClip", "OK") == ok_before + 3;
       log = daemon_.LogText()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(rpc_->ClipCount(), 6);
  EXPECT_EQ(LoggedCalls(log, "UploadClip", "OK"), ok_before + 3) << Tail(log);
  EXPECT_EQ(log.find("empty stream"), std::string::npos) << Tail(log);
  EXPECT_EQ(DeadlineLines(log), cut_before + 2) << Tail(log);
}

}  // namespace
}  // namespace motiondb::testing
