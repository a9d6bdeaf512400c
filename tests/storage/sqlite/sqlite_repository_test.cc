// What the SQLite backend (storage/sqlite/sqlite_repository.cc) adds to the Repository
// contract that repository_test.cc checks on every backend:
// - group commit in PutClip: concurrent callers share transactions, yet each gets its own
//   result, a clip that fails inside a group is undone alone, and everything acknowledged is
//   stored (tests/integration checks that it survives SIGKILL);
// - the connection settings: a new library's page size, an existing library's kept; a clip's
//   large savepoint journal still undoes that clip alone;
// - PutClip returns the stored clip's metadata (PutResult::info) so the upload handler need not
//   read it back: exactly what GetClip returns, for a new clip (with tags and provenance) and
//   for bytes that were already stored under another name.
#include "storage/sqlite/sqlite_repository.h"

#include <gtest/gtest.h>

#include <atomic>
#include <barrier>
#include <map>
#include <thread>

#include "storage/content_id.h"
#include "storage/sqlite/sqlite_handle.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::MakeClip;
using testing::MakeSignature;
using testing::TempDir;

NewClip Make(const std::string& name, unsigned seed) {
  NewClip c;
  c.name = name;
  c.clip = MakeClip(5, 30, seed);
  c.source = testing::SourceOf(c.clip);
  c.signature = MakeSignature(c.clip, {0, 1}, 2.0 + seed % 7, 0.25, seed);
  return c;
}

std::int64_t CountRows(const std::string& path, const char* table) {
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  if (!db.ok()) return -1;
  Result<Statement> st = db->Prepare(std::string("SELECT count(*) FROM ") + table);
  if (!st.ok()) return -1;
  Result<bool> row = st->Step();
  return row.ok() && *row ? st->Int(0) : -1;
}

class GroupCommitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.File("db.sqlite");
    SqliteOptions o;
    o.path = path_;
    auto r = SqliteRepository::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    repo_ = std::move(*r);
  }
  TempDir dir_;
  std::string path_;
  std::unique_ptr<Repository> repo_;
};

constexpr int kThreads = 8;
constexpr int kPerThread = 30;

// Every caller's own clip, id and created flag come back to it, also for clips sent twice at
// once (exactly one caller creates such a clip, the other finds it).
TEST_F(GroupCommitTest, ConcurrentCallersEachGetTheirOwnResult) {
  std::vector<std::vector<Result<PutResult>>> results(kThreads);
  std::vector<std::vector<std::string>> sources(kThreads);
  std::barrier start(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      start.arrive_and_wait();  // all at once, so the writer finds several queued
      for (int i = 0; i < kPerThread; ++i) {
        // Seeds repeat across thread pairs (t, t ^ 1) every third clip: concurrent duplicates.
        const unsigned seed = i % 3 == 0 ? 100000 + (t / 2) * 1000 + i : t * 1000 + i;
        NewClip c = Make("t" + std::to_string(t) + "-" + std::to_string(i), seed);
        sources[t].push_back(c.source);
        results[t].push_back(repo_->PutClip(c));
      }
    });
  }
  for (auto& th : threads) th.join();

  std::map<std::string, int> created_per_id;
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kPerThread; ++i) {
      const auto& r = results[t][i];
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      EXPECT_EQ(r->id, ContentId(sources[t][i])) << "thread " << t << " clip " << i;
      created_per_id[r->id] += r->created ? 1 : 0;
      auto stored = repo_->GetClip(r->id);
      ASSERT_TRUE(stored.ok()) << stored.status().ToString();
    }
  }
  for (const auto& [id, created] : created_per_id) EXPECT_EQ(created, 1) << id;
  EXPECT_EQ(CountRows(path_, "clips"), static_cast<std::int64_t>(created_per_id.size()));
  EXPECT_EQ(CountRows(path_, "clip_motion"), 0) << "a clip's motion is its source, parsed again";
}

// Bad clips (a signature that fails a schema constraint on the last insert, after the clip,
// tags, source and motion rows) sent at the same time as good ones: each bad caller gets its
// error, every good one is stored, and nothing of a bad clip is left behind.
TEST_F(GroupCommitTest, FailedClipInAGroupFailsAloneAndLeavesNothing) {
  std::vector<std::vector<Result<PutResult>>> results(kThreads);
  std::vector<std::vector<std::string>> sources(kThreads);
  std::barrier start(kThreads);
  std::vector<std::thread> threads;
  auto is_bad = [](int t, int i) { return (t + i) % 4 == 0; };
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      start.arrive_and_wait();
      for (int i = 0; i < kPerThread; ++i) {
        NewClip c = Make("c" + std::to_string(t) + "-" + std::to_string(i), t * 1000 + i);
        if (is_bad(t, i)) {
          c.tags = {{"bad", "yes"}};
          c.signature.grouping.clusters[0].stddev = -1.0;
        }
        sources[t].push_back(c.source);
        results[t].push_back(repo_->PutClip(c));
      }
    });
  }
  for (auto& th : threads) th.join();

  int good = 0;
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kPerThread; ++i) {
      const auto& r = results[t][i];
      const std::string id = ContentId(sources[t][i]);
      if (is_bad(t, i)) {
        EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << r.status().ToString();
        EXPECT_EQ(repo_->GetClip(id).status().code(), StatusCode::kNotFound);
      } else {
        ASSERT_TRUE(r.ok()) << "thread " << t << " clip " << i << ": " << r.status().ToString();
        EXPECT_TRUE(r->created);
        EXPECT_EQ(r->id, id);
        EXPECT_TRUE(repo_->GetClip(id).ok());
        ++good;
      }
    }
  }
  for (const char* table :
       {"clips", "clip_sources", "signatures", "signature_features", "clip_major"}) {
    EXPECT_EQ(CountRows(path_, table), good) << table;
  }
  EXPECT_EQ(CountRows(path_, "clip_tags"), 0);  // only bad clips had tags
}

// What was acknowledged is in the file, read back on a fresh connection after reopening.
TEST_F(GroupCommitTest, AcknowledgedClipsSurviveReopen) {
  std::vector<std::string> ids(kThreads * 4);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 4; ++i) {
        auto r = repo_->PutClip(Make("r", 50000 + t * 10 + i));
        if (r.ok()) ids[t * 4 + i] = r->id;
      }
    });
  }
  for (auto& th : threads) th.join();
  repo_.reset();
  SqliteOptions o;
  o.path = path_;
  auto reopened = SqliteRepository::Open(o);
  ASSERT_TRUE(reopened.ok());
  for (const auto& id : ids) {
    ASSERT_FALSE(id.empty());
    auto data = (*reopened)->GetClipData(id);
    ASSERT_TRUE(data.ok()) << data.status().ToString();
    EXPECT_EQ(data->motion.frames, 30);
  }
}

void ExpectSameInfo(const ClipInfo& a, const ClipInfo& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.tags, b.tags);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.frame_time, b.frame_time);
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_EQ(a.skeleton_id, b.skeleton_id);
  EXPECT_EQ(a.created_unix_ms, b.created_unix_ms);
  EXPECT_EQ(a.byte_size, b.byte_size);
  EXPECT_EQ(a.reader_version, b.reader_version);
  ASSERT_EQ(a.provenance.has_value(), b.provenance.has_value());
  if (a.provenance) {
    EXPECT_EQ(a.provenance->parent_ids, b.provenance->parent_ids);
    EXPECT_EQ(a.provenance->parameters_json, b.provenance->parameters_json);
  }
}

TEST(SqlitePutInfoTest, PutReturnsWhatGetClipReads) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  auto repo = SqliteRepository::Open(o);
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();

  NewClip a;
  a.name = "first name";
  a.tags = {{"style", "normal"}, {"take", "3"}};
  a.clip = MakeClip(4, 12, 7);
  a.source = testing::SourceOf(a.clip);
  a.signature = MakeSignature(a.clip, {0, 1}, 3.0, 0.5, 7);
  a.provenance = Provenance{{std::string(64, 'a'), std::string(64, 'b')}, R"({"cut_a":3})"};
  Result<PutResult> put = (*repo)->PutClip(a);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  ASSERT_TRUE(put->created);
  ASSERT_TRUE(put->info.has_value());
  Result<StoredClip> got = (*repo)->GetClip(put->id);
  ASSERT_TRUE(got.ok());
  ExpectSameInfo(*put->info, got->info);

  // The same bytes again under another name and without provenance: the stored clip is kept,
  // and its metadata (first name, tags, provenance) is what comes back.
  NewClip again;
  again.name = "second name";
  again.source = a.source;
  again.clip = MakeClip(4, 12, 7);
  again.signature = a.signature;
  Result<PutResult> second = (*repo)->PutClip(again);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_FALSE(second->created);
  ASSERT_TRUE(second->info.has_value());
  ExpectSameInfo(*second->info, got->info);
  EXPECT_EQ(second->info->name, "first name");
}

// A large source is written into its row piece by piece: SQLite's own memory stays far below
// the value's size (a bound blob is first copied whole into the row's record: 60 MB more for
// this source), and it reads back byte for byte, as does the clip parsed from it.
TEST(SqliteLargeBlobTest, LargeValuesAreWrittenWithoutACopyOfEachInMemory) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  o.source_files = false;  // the source in its row too (source_files_test.cc: beside it)
  auto repo = SqliteRepository::Open(o);
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  NewClip big;
  big.name = "big";
  big.clip = MakeClip(5, 200'000, 3);
  big.source = testing::SourceOf(big.clip);
  ASSERT_GT(big.source.size(), 40u << 20);
  big.signature = MakeSignature(big.clip, {0, 1}, 3.0, 0.5, 3);
  const std::int64_t before = sqlite3_memory_used();
  ASSERT_GT(before, 0) << "SQLite's memory statistics are off: nothing to measure";
  sqlite3_memory_highwater(/*reset=*/1);
  Result<PutResult> put = (*repo)->PutClip(big);
  const std::int64_t peak = sqlite3_memory_highwater(/*reset=*/0) - before;
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  // The writer's page cache may fill up with the clip's pages; a copy of the value would not fit.
  EXPECT_LT(peak, kWriterCacheKiB * 1024ll + (12 << 20))
      << "SQLite held " << peak << " bytes while the clip was written";
  Result<std::string> source = (*repo)->GetClipSource(put->id);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  EXPECT_TRUE(*source == big.source);
  Result<Clip> data = (*repo)->GetClipData(put->id);
  ASSERT_TRUE(data.ok()) << data.status().ToString();
  testing::ExpectSameClip(big.clip, *data);
}

std::int64_t PageSize(const std::string& path) {
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  if (!db.ok()) return -1;
  Result<Statement> st = db->Prepare("PRAGMA page_size");
  if (!st.ok()) return -1;
  Result<bool> row = st->Step();
  return row.ok() && *row ? st->Int(0) : -1;
}

TEST(SqliteSettingsTest, NewLibraryGetsTheLargerPageSize) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  {
    auto repo = SqliteRepository::Open(o);
    ASSERT_TRUE(repo.ok()) << repo.status().ToString();
    ASSERT_TRUE((*repo)->PutClip(Make("a", 1)).ok());
  }
  EXPECT_EQ(PageSize(o.path), kNewLibraryPageSize);
}

// A library made with 4 KiB pages (every one before the larger page size) keeps them: WAL mode
// cannot change the page size, and the repository must not fail trying.
TEST(SqliteSettingsTest, ExistingLibraryKeepsItsPageSize) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  {
    Result<Database> db = Database::Open(o.path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, 1000);
    ASSERT_TRUE(db.ok()) << db.status().ToString();
    ASSERT_TRUE(db->Exec("PRAGMA page_size = 4096; PRAGMA journal_mode = WAL; "
                         "CREATE TABLE older(x); DROP TABLE older")
                    .ok());
  }
  ASSERT_EQ(PageSize(o.path), 4096);
  for (int round = 0; round < 2; ++round) {
    auto repo = SqliteRepository::Open(o);
    ASSERT_TRUE(repo.ok()) << repo.status().ToString();
    Result<PutResult> put = (*repo)->PutClip(Make("r" + std::to_string(round), 10 + round));
    ASSERT_TRUE(put.ok()) << put.status().ToString();
    EXPECT_TRUE((*repo)->GetClipData(put->id).ok());
  }
  EXPECT_EQ(PageSize(o.path), 4096);
}

std::string RandomBytes(std::size_t n, std::uint32_t seed) {
  std::string s(n, '\0');
  for (char& c : s) {
    seed = seed * 1664525u + 1013904223u;
    c = static_cast<char>(seed >> 24);
  }
  return s;
}

// A large clip written into the pages a deleted one freed journals their old content in its
// savepoint (in memory, temp_store): when that clip fails on its last row it is still undone
// alone, the clip after it in the group is stored, and the file is consistent.
TEST(SqliteSettingsTest, LargeSavepointJournalStillUndoesItsClipAlone) {
  TempDir dir;
  SqliteOptions o;
  o.path = dir.File("db.sqlite");
  auto repo = SqliteRepository::Open(o);
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  const std::size_t big_bytes = 16u << 20;
  {
    NewClip first = Make("first", 100);
    first.source = RandomBytes(big_bytes, 1);  // random: stored raw, its full size
    Result<PutResult> put = (*repo)->PutClip(first);
    ASSERT_TRUE(put.ok()) << put.status().ToString();
    const Status deleted = (*repo)->DeleteClip(put->id);
    ASSERT_TRUE(deleted.ok()) << deleted.ToString();
  }
  std::vector<NewClip> group(2);
  group[0] = Make("bad", 101);
  group[0].source = RandomBytes(big_bytes, 2);
  group[0].signature.grouping.clusters[0].stddev = -1.0;  // fails the last insert
  group[1] = Make("good", 102);
  std::vector<Result<PutResult>> put = (*repo)->PutClips(group);
  ASSERT_EQ(put.size(), 2u);
  EXPECT_EQ(put[0].status().code(), StatusCode::kInvalidArgument) << put[0].status().ToString();
  ASSERT_TRUE(put[1].ok()) << put[1].status().ToString();
  EXPECT_EQ((*repo)->GetClip(ContentId(group[0].source)).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE((*repo)->GetClipData(put[1]->id).ok());
  repo->reset();
  for (const char* table : {"clips", "clip_sources", "signatures"}) {
    EXPECT_EQ(CountRows(o.path, table), 1) << table;
  }
  Result<Database> db = Database::Open(o.path, SQLITE_OPEN_READONLY, 1000);
  ASSERT_TRUE(db.ok());
  Result<Statement> check = db->Prepare("PRAGMA integrity_check");
  ASSERT_TRUE(check.ok());
  Result<bool> row = check->Step();
  ASSERT_TRUE(row.ok() && *row);
  EXPECT_EQ(check->Text(0), "ok");
}

}  // namespace
}  // namespace motiondb
