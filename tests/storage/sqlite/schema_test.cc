#include "storage/sqlite/schema.h"

#include <gtest/gtest.h>

#include "storage/content_id.h"
#include "storage/paper_query.h"
#include "storage/row_codec.h"
#include "storage/sqlite/sqlite_repository.h"
#include "tests/storage/storage_fixtures.h"
#include "tests/test_support.h"

namespace motiondb {
namespace {

using testing::TempDir;

// Builds a database from SQL text without the repository (as an old build would have left it).
void ExecFile(const std::string& db_path, const std::string& sql) {
  Result<Database> db = Database::Open(db_path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, 1000);
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  Status s = db->Exec(sql.c_str());
  ASSERT_TRUE(s.ok()) << s.ToString();
}

int VersionOf(const std::string& path) {
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  EXPECT_TRUE(db.ok());
  Result<int> v = SchemaVersion(*db);
  EXPECT_TRUE(v.ok());
  return v.ok() ? *v : -1;
}

std::int64_t CountRows(const std::string& path, const std::string& table) {
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  EXPECT_TRUE(db.ok());
  if (!db.ok()) return -1;
  Result<Statement> st = db->Prepare("SELECT count(*) FROM " + table);
  EXPECT_TRUE(st.ok());
  if (!st.ok()) return -1;
  Result<bool> row = st->Step();
  return row.ok() && *row ? st->Int(0) : -1;
}

TEST(SchemaTest, FreshDatabaseIsAtCurrentVersion) {
  TempDir dir;
  const std::string path = dir.File("fresh.sqlite");
  SqliteOptions o;
  o.path = path;
  ASSERT_TRUE(SqliteRepository::Open(o).ok());
  EXPECT_EQ(VersionOf(path), kSchemaVersion);
  // Opening again applies nothing and keeps the version.
  ASSERT_TRUE(SqliteRepository::Open(o).ok());
  EXPECT_EQ(VersionOf(path), kSchemaVersion);
}

TEST(SchemaTest, MigratesPinnedVersion1Database) {
  TempDir dir;
  const std::string path = dir.File("v1.sqlite");
  ExecFile(path, testing::ReadFile(testing::TestDataDir() / "storage" / "schema_v1.sql"));
  ASSERT_EQ(VersionOf(path), 1);

  SqliteOptions o;
  o.path = path;
  Result<std::unique_ptr<Repository>> opened = SqliteRepository::Open(o);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  EXPECT_EQ(VersionOf(path), kSchemaVersion);

  // The three clips, as the fixture's comment says they were made.
  const std::string ids[3] = {ContentId("v1 fixture source 0\n"),
                              ContentId("v1 fixture source 1\n"),
                              ContentId("v1 fixture source 2\n")};
  EXPECT_EQ(ids[0], "5bb20492a0a3654cf91daa7d11e1b302215dac5b447708fa1a6e6285ea347384");
  Result<ClipPage> page = repo.ListClips({});
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->clips.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    Result<StoredClip> c = repo.GetClip(ids[i]);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->info.name, "v1_clip_" + std::to_string(i));
    EXPECT_EQ(c->info.frames, 6 + i);
    EXPECT_EQ(c->info.reader_version, 0) << "unknown for rows stored before version 3";
    Clip expected = testing::MakeClip(5, 6 + i, 40 + i, i == 2 ? "Other" : "J");
    Result<Clip> data = repo.GetClipData(ids[i]);
    ASSERT_TRUE(data.ok()) << data.status().ToString();
    testing::ExpectSameClip(expected, *data);
    EXPECT_EQ(*repo.GetClipSource(ids[i]), "v1 fixture source " + std::to_string(i) + "\n");
  }
  // Its signature blobs are codec version 1 (before missing_slots): still read exactly.
  {
    Clip clip = testing::MakeClip(5, 6, 40);
    Signature expected = testing::MakeSignature(clip, {0, 1}, 2.0, 0.5, 40);
    expected.missing_slots.clear();
    expected.version = 1;  // the fixture's rows were written with kSignatureVersion 1
    testing::ExpectSameSignature(expected, repo.GetClip(ids[0])->signature);
  }
  Result<StoredClip> c1 = repo.GetClip(ids[1]);
  EXPECT_EQ(c1->info.tags, (Tags{{"action", "walk"}}));
  ASSERT_TRUE(c1->info.provenance.has_value());
  EXPECT_EQ(c1->info.provenance->parent_ids, std::vector<std::string>{ids[0]});

  // Migration 2 backfilled the canonical major keys from the stored signatures: clips 0 and 1
  // share major {J0, J1} (canonical canon_J0, canon_J1), EC 2.0 and 2.1, sigma 0.5.
  const Signature q = repo.GetClip(ids[0])->signature;
  for (MajorMatch m : {MajorMatch::kNames, MajorMatch::kCanonical}) {
    Result<std::vector<PaperCandidate>> found = repo.FindPaperSimilar(q, m);
    ASSERT_TRUE(found.ok());
    ASSERT_EQ(found->size(), 2u);
    EXPECT_EQ((*found)[0].id, ids[0]);
    EXPECT_EQ((*found)[1].id, ids[1]);
    EXPECT_NEAR((*found)[1].delta_energy, 0.1, 1e-12);
  }
  // Clip 2's major joint has no canonical name: not findable by canonical key.
  const Signature q2 = repo.GetClip(ids[2])->signature;
  EXPECT_EQ(repo.FindPaperSimilar(q2, MajorMatch::kNames)->size(), 1u);
  EXPECT_TRUE(repo.FindPaperSimilar(q2, MajorMatch::kCanonical)->empty());

  // New writes work on the migrated file.
  NewClip n;
  n.name = "after_migration";
  n.clip = testing::MakeClip(5, 3, 1);
  n.source = testing::SourceOf(n.clip);
  n.signature = testing::MakeSignature(n.clip, {0, 1}, 2.05, 0.5);
  // Same settings as the fixture's rows (signature version 1), so the paper query below sees it.
  n.signature.version = q.version;
  Result<PutResult> put = repo.PutClip(n);
  ASSERT_TRUE(put.ok());
  EXPECT_EQ(repo.GetClip(put->id)->info.reader_version, kBvhReaderVersion);
  EXPECT_EQ(repo.FindPaperSimilar(q, MajorMatch::kCanonical)->size(), 3u);
  // The old clips' motion rows are read as stored (above); the new clip has none, and its
  // motion is its source parsed again.
  Result<Clip> n_data = repo.GetClipData(put->id);
  ASSERT_TRUE(n_data.ok()) << n_data.status().ToString();
  testing::ExpectSameClip(n.clip, *n_data);
  EXPECT_EQ(CountRows(path, "clip_motion"), 3);
}

// A version-4 database (before clip_sources.codec): its raw source row reads byte-exact after
// migration 5, whole and in ranges, and new clips in the same file are stored compressed.
TEST(SchemaTest, MigratesPinnedVersion4DatabaseWithRawSources) {
  TempDir dir;
  const std::string path = dir.File("v4.sqlite");
  ExecFile(path, testing::ReadFile(testing::TestDataDir() / "storage" / "schema_v4.sql"));
  ASSERT_EQ(VersionOf(path), 4);
  const std::string bvh =
      testing::ReadFile(testing::TestDataDir() / "storage" / "schema_v4_clip.bvh");
  const std::string id = ContentId(bvh);
  ASSERT_EQ(id, "bce179510f60ba1f2102fe8ba17fd201760e446e001ea31f5b8117dd836345c5");

  SqliteOptions o;
  o.path = path;
  Result<std::unique_ptr<Repository>> opened = SqliteRepository::Open(o);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Repository& repo = **opened;
  EXPECT_EQ(VersionOf(path), kSchemaVersion);
  Result<std::string> source = repo.GetClipSource(id);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  EXPECT_EQ(*source, bvh);
  EXPECT_EQ(*repo.ReadClipSource(id, 100, 50), bvh.substr(100, 50));
  Result<StoredClip> c = repo.GetClip(id);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->info.byte_size, static_cast<std::int64_t>(bvh.size()));
  EXPECT_EQ(c->info.tags, (Tags{{"set", "v4"}}));
  ASSERT_TRUE(repo.GetClipData(id).ok());

  // A new clip of the same size class is stored with codec 1, the old row keeps codec 0.
  NewClip n;
  n.name = "after_migration_5";
  n.source = bvh + "\n# a different clip\n";
  n.clip = testing::MakeClip(5, 3, 1);
  n.signature = testing::MakeSignature(n.clip, {0, 1}, 2.05, 0.5);
  Result<PutResult> put = repo.PutClip(n);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_EQ(*repo.GetClipSource(put->id), n.source);
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  ASSERT_TRUE(db.ok());
  Result<Statement> st = db->Prepare("SELECT clip_id, codec FROM clip_sources ORDER BY codec");
  ASSERT_TRUE(st.ok());
  ASSERT_TRUE(*st->Step());
  EXPECT_EQ(st->Text(0), id);
  EXPECT_EQ(st->Int(1), 0);
  ASSERT_TRUE(*st->Step());
  EXPECT_EQ(st->Text(0), put->id);
  EXPECT_EQ(st->Int(1), 1);
}

// The query plan of `sql` (EXPLAIN QUERY PLAN's detail column, one line a step).
std::string PlanOf(Database& db, const std::string& sql) {
  Result<Statement> st = db.Prepare("EXPLAIN QUERY PLAN " + sql);
  EXPECT_TRUE(st.ok()) << st.status().ToString();
  std::string plan;
  while (st.ok()) {
    Result<bool> row = st->Step();
    if (!row.ok() || !*row) break;
    plan += std::string(st->Text(3)) + "\n";
  }
  return plan;
}

// Version 6 drops the two indexes that repeated a primary key in another column order; the
// lookups they served use the primary keys, and a clip of the migrated file still deletes
// with all its rows.
TEST(SchemaTest, Version6DropsTheIndexesThePrimaryKeysServe) {
  TempDir dir;
  const std::string path = dir.File("v4.sqlite");
  ExecFile(path, testing::ReadFile(testing::TestDataDir() / "storage" / "schema_v4.sql"));
  const std::string id = "bce179510f60ba1f2102fe8ba17fd201760e446e001ea31f5b8117dd836345c5";
  SqliteOptions o;
  o.path = path;
  Result<std::unique_ptr<Repository>> opened = SqliteRepository::Open(o);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_EQ(VersionOf(path), kSchemaVersion);
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  ASSERT_TRUE(db.ok());
  {
    Result<Statement> dropped = db->Prepare(
        "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name IN "
        "('clip_major_by_settings', 'signature_features_by_clip')");
    ASSERT_TRUE(dropped.ok() && *dropped->Step());
    EXPECT_EQ(dropped->Int(0), 0);
  }  // its read ends here: the counts below see the delete

  // What a deleted signature's ON DELETE CASCADE looks up (the same in clip_major as GetMajors).
  const std::pair<std::string, const char*> lookups[] = {
      {"SELECT 1 FROM signature_features WHERE clip_id = ?1 AND settings = ?2",
       "sqlite_autoindex_signature_features_1 (settings=? AND clip_id=?)"},
      {std::string("SELECT ") + kMajorColumns +
           " FROM clip_major WHERE clip_id = ?1 AND settings = ?2",
       "sqlite_autoindex_clip_major_1 (clip_id=? AND settings=?)"},
  };
  for (const auto& [sql, index] : lookups) {
    const std::string plan = PlanOf(*db, sql);
    EXPECT_NE(plan.find(std::string("INDEX ") + index), std::string::npos) << sql << "\n" << plan;
  }

  Repository& repo = **opened;
  ASSERT_TRUE(repo.DeleteClip(id).ok());
  for (const char* table : {"signatures", "signature_features", "clip_major"}) {
    Result<Statement> left =
        db->Prepare(std::string("SELECT count(*) FROM ") + table + " WHERE clip_id = ?1");
    ASSERT_TRUE(left.ok());
    left->BindText(1, id);
    ASSERT_TRUE(*left->Step());
    EXPECT_EQ(left->Int(0), 0) << table;
  }
}

TEST(SchemaTest, RefusesNewerSchema) {
  TempDir dir;
  const std::string path = dir.File("future.sqlite");
  ExecFile(path, "CREATE TABLE t(x); PRAGMA user_version = 99;");
  SqliteOptions o;
  o.path = path;
  Result<std::unique_ptr<Repository>> r = SqliteRepository::Open(o);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
  EXPECT_EQ(VersionOf(path), 99);
}

TEST(SchemaTest, FailedMigrationKeepsPreviousVersion) {
  TempDir dir;
  const std::string path = dir.File("broken.sqlite");
  // A version-1 database whose clip_major table is missing: migration 2 must fail as a whole.
  std::string sql = testing::ReadFile(testing::TestDataDir() / "storage" / "schema_v1.sql");
  sql += "DROP INDEX clip_major_lookup; DROP INDEX clip_major_by_settings; DROP TABLE clip_major;";
  ExecFile(path, sql);
  SqliteOptions o;
  o.path = path;
  Result<std::unique_ptr<Repository>> r = SqliteRepository::Open(o);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("version 2"), std::string::npos) << r.status().ToString();
  EXPECT_EQ(VersionOf(path), 1);
}

TEST(SchemaTest, MajorKeysAreSortedSets) {
  Clip clip = testing::MakeClip(6, 2, 1);
  Signature a = testing::MakeSignature(clip, {4, 1}, 1, 1);
  EXPECT_EQ(MajorNameKey(a), "J1\nJ4");
  EXPECT_EQ(MajorCanonicalKey(a), "canon_J1\ncanon_J4");
  Signature b = testing::MakeSignature(clip, {1, 3}, 1, 1);  // J3 has no canonical name
  EXPECT_EQ(MajorCanonicalKey(b), "");
}

}  // namespace
}  // namespace motiondb

namespace motiondb {
namespace {

// The paper criterion is answered by an index range, never a scan of clip_major.
TEST(SchemaTest, PaperQueriesUseTheIndex) {
  testing::TempDir dir;
  const std::string path = dir.File("plan.sqlite");
  SqliteOptions o;
  o.path = path;
  ASSERT_TRUE(SqliteRepository::Open(o).ok());
  Result<Database> db = Database::Open(path, SQLITE_OPEN_READONLY, 1000);
  ASSERT_TRUE(db.ok());
  const std::pair<MajorMatch, const char*> cases[] = {
      {MajorMatch::kNames, "clip_major_lookup"}, {MajorMatch::kCanonical, "clip_major_canonical"}};
  for (const auto& [match, index] : cases) {
    const std::string sql = PaperRangeSql(match, "?");
    Result<Statement> st = db->Prepare(std::string("EXPLAIN QUERY PLAN ") + sql);
    ASSERT_TRUE(st.ok()) << st.status().ToString();
    std::string plan;
    for (;;) {
      Result<bool> row = st->Step();
      ASSERT_TRUE(row.ok());
      if (!*row) break;
      plan += std::string(st->Text(3)) + "\n";
    }
    EXPECT_NE(plan.find(std::string("USING INDEX ") + index + " (settings=? AND "),
              std::string::npos)
        << plan;
    EXPECT_EQ(plan.find("SCAN m"), std::string::npos) << plan;
  }
}

}  // namespace
}  // namespace motiondb
