// The PostgreSQL schema: versioning in schema_version, migration exactly once when several
// processes open at once, refusal of a newer schema, and the paper-criterion indexes; and the
// connection's note of a large value sent or received (its buffers are shed on return).
// Skipped unless MOTIONDB_TEST_POSTGRES is set (scripts/with-postgres.sh).
#include "storage/postgres/pg_schema.h"

#include <gtest/gtest.h>

#include <thread>

#include "storage/candidate_store.h"
#include "storage/paper_query.h"
#include "storage/postgres/postgres_repository.h"
#include "tests/storage/storage_fixtures.h"

namespace motiondb {
namespace {

using testing::Backend;
using testing::TestLibrary;

std::int64_t QueryInt(PgConnection& c, const char* sql) {
  Result<PgResult> r = c.Exec(sql);
  EXPECT_TRUE(r.ok()) << sql << ": " << r.status().ToString();
  return r.ok() && r->rows() > 0 ? r->Int(0, 0) : -1;
}

TEST(PostgresSchemaTest, FreshLibraryIsAtCurrentVersionAndReopenChangesNothing) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM schema_version"), 1);
  ASSERT_TRUE(lib.Open().ok());
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM schema_version"), 1);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM meta"), 1) << "one page-token secret";
}

TEST(PostgresSchemaTest, ReplicasOpeningAtOnceMigrateOnce) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  constexpr int kOpeners = 6;
  std::vector<std::thread> threads;
  std::vector<Status> results(kOpeners);
  for (int i = 0; i < kOpeners; ++i) {
    threads.emplace_back([&, i] {
      Result<std::unique_ptr<Repository>> r = lib.Open(false, 1);
      results[i] = r.ok() ? Status::Ok() : r.status();
    });
  }
  for (std::thread& t : threads) t.join();
  for (const Status& s : results) EXPECT_TRUE(s.ok()) << s.ToString();
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM schema_version"), 1);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM meta"), 1);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM library_generation"), 1);
}

TEST(PostgresSchemaTest, NewerSchemaIsRefused) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->Run("UPDATE schema_version SET version = 99").ok());
  Result<std::unique_ptr<Repository>> r = lib.Open();
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
  EXPECT_NE(r.status().message().find("99"), std::string::npos) << r.status().ToString();
  r = lib.Open(/*read_only=*/true);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
}

TEST(PostgresSchemaTest, ReadOnlyOpenOfAnEmptySchemaIsRefused) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  Result<std::unique_ptr<Repository>> r = lib.Open(/*read_only=*/true);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
}

// A library made by a build at schema version 1 (no change log) is migrated to the current
// version on open, and its writes are logged from then on.
TEST(PostgresSchemaTest, VersionOneLibraryGetsTheChangeLog) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  // Back to version 1: what versions 2 to 4 added, removed.
  ASSERT_TRUE(c->Run("DROP TRIGGER feature_changes_log ON signature_features; "
                     "DROP FUNCTION motiondb_log_feature_change(); DROP TABLE feature_changes; "
                     "ALTER TABLE clip_sources DROP COLUMN codec; "
                     "DROP TABLE replica_positions; DROP TABLE feature_changes_pruned; "
                     "UPDATE schema_version SET version = 1")
                  .ok());
  EXPECT_EQ(*PgSchemaVersion(*c), 1);
  Result<std::unique_ptr<Repository>> repo = lib.Open();
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM feature_changes"), 0);
  NewClip clip;
  clip.name = "after migration";
  clip.source = "bytes after migration";
  clip.clip = testing::MakeClip(4, 10, 3);
  clip.signature = testing::MakeSignature(clip.clip, {0}, 2.0, 0.5);
  ASSERT_TRUE((*repo)->PutClip(clip).ok());
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM feature_changes"), 1);
  Result<CandidateStore::FeatureChanges> changes =
      (*repo)->candidates()->FeatureChangesSince({}, 0);
  ASSERT_TRUE(changes.ok()) << changes.status().ToString();
  EXPECT_EQ(changes->clip_ids.size(), 1u);
  EXPECT_FALSE(changes->pruned);
  // Version 4: nothing pruned yet, no replica recorded.
  EXPECT_EQ(QueryInt(*c, "SELECT through FROM feature_changes_pruned"), 0);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM replica_positions"), 0);
}

// A library at schema version 2 (before clip_sources.codec) holds raw sources; after migration
// 3 they read byte-exact, whole and in ranges, and new clips are stored compressed.
TEST(PostgresSchemaTest, VersionTwoLibraryKeepsRawSourcesReadable) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  std::string source = "HIERARCHY\n";
  while (source.size() < 5000) source += "0.25 1.5 -3.75 90.0 0.0 0.0\n";
  NewClip old_clip;
  old_clip.name = "written by version 2";
  old_clip.source = source;
  old_clip.clip = testing::MakeClip(4, 10, 3);
  old_clip.signature = testing::MakeSignature(old_clip.clip, {0}, 2.0, 0.5);
  std::string old_id;
  {
    Result<std::unique_ptr<Repository>> repo = lib.Open();
    ASSERT_TRUE(repo.ok()) << repo.status().ToString();
    Result<PutResult> put = (*repo)->PutClip(old_clip);
    ASSERT_TRUE(put.ok()) << put.status().ToString();
    old_id = put->id;
  }
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  // The row as version 2 wrote it: the raw bytes, no codec column.
  Result<PgResult> raw = c->Exec("UPDATE clip_sources SET bytes = $2 WHERE clip_id = $1",
                                 PgParams().Text(old_id).Bytea(source));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  ASSERT_TRUE(c->Run("ALTER TABLE clip_sources DROP COLUMN codec; "
                     "DROP TABLE replica_positions; DROP TABLE feature_changes_pruned; "
                     "UPDATE schema_version SET version = 2")
                  .ok());
  Result<std::unique_ptr<Repository>> repo = lib.Open();
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c, "SELECT codec FROM clip_sources"), 0);
  EXPECT_EQ(*(*repo)->GetClipSource(old_id), source);
  EXPECT_EQ(*(*repo)->ReadClipSource(old_id, 4000, 2000), source.substr(4000));
  NewClip fresh;
  fresh.name = "written by version 3";
  fresh.source = source + "1 2 3\n";
  fresh.clip = testing::MakeClip(4, 10, 3);
  fresh.signature = testing::MakeSignature(fresh.clip, {0}, 2.0, 0.5);
  Result<PutResult> put = (*repo)->PutClip(fresh);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM clip_sources WHERE codec = 1"), 1);
  EXPECT_EQ(*(*repo)->GetClipSource(put->id), fresh.source);
  EXPECT_EQ(*(*repo)->ReadClipSource(put->id, 10, 20), fresh.source.substr(10, 20));
}

// The candidate queries can run from the B-tree (settings, key, ec) indexes. Sequential scans
// are disabled because on a tiny table the planner rightly prefers them.
TEST(PostgresSchemaTest, PaperQueriesUseTheIndexes) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->Run("SET enable_seqscan = off; SET enable_bitmapscan = off").ok());
  for (auto [match, index] : {std::pair{MajorMatch::kNames, "clip_major_lookup"},
                              std::pair{MajorMatch::kCanonical, "clip_major_canonical"}}) {
    const std::string sql = PaperRangeSql(match, "$");
    Result<PgResult> plan =
        c->Exec(std::string("EXPLAIN ") + sql,
                PgParams().Text("v2;rotvec;per-second;k0").Bytea("Hips").Float8(1).Float8(2));
    ASSERT_TRUE(plan.ok()) << plan.status().ToString();
    std::string text;
    for (int i = 0; i < plan->rows(); ++i) text += plan->String(i, 0) + "\n";
    EXPECT_NE(text.find(std::string("Index Scan using ") + index), std::string::npos) << text;
  }
}

// Version 5 drops the two indexes that repeated a primary key in another column order, on a
// library at version 4 that has them; the lookups they served use the primary keys, and a
// clip still deletes with all its rows.
TEST(PostgresSchemaTest, VersionFiveDropsTheIndexesThePrimaryKeysServe) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  std::string id;
  std::string settings;
  {
    Result<std::unique_ptr<Repository>> repo = lib.Open();
    ASSERT_TRUE(repo.ok()) << repo.status().ToString();
    // Enough clips of one settings that a lookup of one clip is cheaper by its key than by
    // the settings' range of another index.
    std::vector<NewClip> clips(100);
    for (std::size_t i = 0; i < clips.size(); ++i) {
      clips[i].name = "written by version 4 #" + std::to_string(i);
      clips[i].source = "bytes of version 4 #" + std::to_string(i);
      clips[i].clip = testing::MakeClip(4, 10, 3);
      clips[i].signature = testing::MakeSignature(clips[i].clip, {0}, 2.0, 0.5);
    }
    settings = SignatureSettings::Of(clips[0].signature).Key();
    for (const Result<PutResult>& put : (*repo)->PutClips(clips)) {
      ASSERT_TRUE(put.ok()) << put.status().ToString();
      if (id.empty()) id = put->id;
    }
  }
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(
      c->Run("CREATE INDEX clip_major_by_settings ON clip_major(settings, clip_id); "
             "CREATE INDEX signature_features_by_clip ON signature_features(clip_id, settings); "
             "UPDATE schema_version SET version = 4")
          .ok());
  Result<std::unique_ptr<Repository>> repo = lib.Open();
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  EXPECT_EQ(*PgSchemaVersion(*c), kPgSchemaVersion);
  EXPECT_EQ(QueryInt(*c,
                     "SELECT count(*) FROM pg_indexes WHERE schemaname = current_schema() AND "
                     "indexname IN ('clip_major_by_settings', 'signature_features_by_clip')"),
            0);

  // What a deleted signature's ON DELETE CASCADE looks up (the same in clip_major as
  // GetMajors). Sequential scans off: on a tiny table the planner rightly prefers them.
  ASSERT_TRUE(c->Run("ANALYZE signature_features, clip_major; SET enable_seqscan = off; "
                     "SET enable_bitmapscan = off")
                  .ok());
  for (auto [sql, index] :
       {std::pair{"SELECT 1 FROM signature_features WHERE clip_id = $1 AND settings = $2",
                  "signature_features_pkey"},
        std::pair{"SELECT 1 FROM clip_major WHERE clip_id = $1 AND settings = $2",
                  "clip_major_pkey"}}) {
    Result<PgResult> plan =
        c->Exec(std::string("EXPLAIN ") + sql, PgParams().Text(id).Text(settings));
    ASSERT_TRUE(plan.ok()) << plan.status().ToString();
    std::string text;
    for (int i = 0; i < plan->rows(); ++i) text += plan->String(i, 0) + "\n";
    EXPECT_NE(text.find(std::string("Scan using ") + index), std::string::npos) << sql << "\n"
                                                                                << text;
  }

  ASSERT_TRUE((*repo)->DeleteClip(id).ok());
  for (const char* table : {"signatures", "signature_features", "clip_major"}) {
    EXPECT_EQ(QueryInt(*c, (std::string("SELECT count(*) FROM ") + table).c_str()), 99) << table;
  }
}

// The change log (schema version 4): pruned below the smallest position of the replicas
// recorded within the stale timeout, "hold" keeping it where it is, a reader behind the pruned
// point told so, and an emptied log still giving readers its last seq.
TEST(PostgresChangeLogTest, PrunedBelowTheLiveReplicasPositionsOnly) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  Result<std::unique_ptr<Repository>> repo = lib.Open();
  ASSERT_TRUE(repo.ok()) << repo.status().ToString();
  CandidateStore& store = *(*repo)->candidates();
  ASSERT_TRUE(store.KeepsReplicaPositions());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok());
  auto put = [&](int i) {
    NewClip clip;
    clip.name = "clip " + std::to_string(i);
    clip.source = "bytes " + std::to_string(i);
    clip.clip = testing::MakeClip(4, 10, i);
    clip.signature = testing::MakeSignature(clip.clip, {0}, 2.0, 0.5);
    ASSERT_TRUE((*repo)->PutClip(clip).ok());
  };
  for (int i = 0; i < 4; ++i) put(i);
  const std::int64_t s4 = QueryInt(*c, "SELECT max(seq) FROM feature_changes");
  const std::int64_t s2 = QueryInt(*c, "SELECT min(seq) + 1 FROM feature_changes");
  ASSERT_TRUE(store.RecordReplicaPosition("a", s4).ok());
  ASSERT_TRUE(store.RecordReplicaPosition("b", s2).ok());
  ASSERT_TRUE(store.RecordReplicaPosition("c", std::nullopt).ok());  // hold: at 0
  EXPECT_EQ(QueryInt(*c, "SELECT seq FROM replica_positions WHERE replica = 'c'"), 0);
  Result<CandidateStore::Pruned> pruned = store.PruneFeatureChanges(std::chrono::hours(1));
  ASSERT_TRUE(pruned.ok()) << pruned.status().ToString();
  EXPECT_EQ(pruned->deleted, 0) << "c holds the log";
  ASSERT_TRUE(store.RecordReplicaPosition("c", s4).ok());
  pruned = store.PruneFeatureChanges(std::chrono::hours(1));
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned->deleted, 2) << "up to b's position";
  EXPECT_EQ(pruned->through, s2);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM feature_changes"), 2);
  // A reader at b's position still catches up; one below it is told it cannot.
  Result<CandidateStore::FeatureChanges> at_b = store.FeatureChangesSince({}, s2);
  ASSERT_TRUE(at_b.ok());
  EXPECT_FALSE(at_b->pruned);
  EXPECT_EQ(at_b->clip_ids.size(), 2u);
  Result<CandidateStore::FeatureChanges> behind = store.FeatureChangesSince({}, s2 - 1);
  ASSERT_TRUE(behind.ok());
  EXPECT_TRUE(behind->pruned);
  EXPECT_TRUE(behind->clip_ids.empty());
  // b goes stale: ignored, its row removed, the log pruned to the others' position.
  ASSERT_TRUE(c->Run("UPDATE replica_positions SET updated_at = now() - interval '2 hours' "
                     "WHERE replica = 'b'")
                  .ok());
  pruned = store.PruneFeatureChanges(std::chrono::hours(1));
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned->through, s4);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM feature_changes"), 0);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM replica_positions"), 2);
  // The emptied log: a build's snapshot covers through s4, and a reader there is not behind.
  Result<std::int64_t> seq =
      store.ForEachFeaturesWithSeq({}, [](const FeatureRow&) { return Status::Ok(); });
  ASSERT_TRUE(seq.ok());
  EXPECT_EQ(*seq, s4);
  Result<CandidateStore::FeatureChanges> none = store.FeatureChangesSince({}, s4);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->pruned);
  EXPECT_EQ(none->last_seq, s4);
  // With no live replica at all, everything is pruned.
  put(9);
  ASSERT_TRUE(c->Run("DELETE FROM replica_positions").ok());
  pruned = store.PruneFeatureChanges(std::chrono::hours(1));
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned->deleted, 1);
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM feature_changes"), 0);
}

TEST(PgConnectionTest, NotesALargeValueSentOrReceived) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  const std::string small(1 << 20, 'x');
  const std::string large(PgConnection::kLargeIoBytes, 'x');
  {
    Result<PgConnection> c = lib.Connect();
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(c->Exec("SELECT length($1::bytea)", PgParams().Bytea(small)).ok());
    EXPECT_FALSE(c->holds_large_buffers());
    ASSERT_TRUE(c->Exec("SELECT length($1::bytea)", PgParams().Bytea(large)).ok());
    EXPECT_TRUE(c->holds_large_buffers()) << "sent";
  }
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE(c->Exec("SELECT convert_to(repeat('x', $1), 'UTF8')",
                      PgParams().Int4(static_cast<std::int32_t>(PgConnection::kLargeIoBytes)))
                  .ok());
  EXPECT_TRUE(c->holds_large_buffers()) << "received";
}

// CopyRow stores a row as INSERT would, its large value sent in pieces; a failed COPY is the
// statement's error (with its SQLSTATE) and leaves the connection usable.
TEST(PgConnectionTest, CopyRowStoresARowInPiecesAndReportsErrors) {
  TestLibrary lib(Backend::kPostgres);
  MOTIONDB_REQUIRE_BACKEND(lib);
  ASSERT_TRUE(lib.Open().ok());
  Result<PgConnection> c = lib.Connect();
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE(c->Run("CREATE TEMP TABLE copied(id text PRIMARY KEY, bytes bytea, n int4, "
                     "extra bytea)")
                  .ok());
  std::string large(3 * PgConnection::kCopyPieceBytes + 12345, '\0');
  for (std::size_t i = 0; i < large.size(); ++i) large[i] = static_cast<char>(i * 31 % 256);
  constexpr const char* kCopy = "COPY copied(id, bytes, n, extra) FROM STDIN (FORMAT binary)";
  ASSERT_TRUE(c->CopyRow(kCopy, PgParams().Text("a").Bytea(large).Int4(-7).Null()).ok());
  Result<PgResult> r = c->Exec("SELECT id, bytes, n, extra IS NULL FROM copied");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->rows(), 1);
  EXPECT_EQ(r->Bytes(0, 0), "a");
  EXPECT_TRUE(r->Bytes(0, 1) == large);
  EXPECT_EQ(r->Int(0, 2), -7);
  EXPECT_EQ(r->String(0, 3), std::string(1, '\1'));  // a binary bool

  const Status again = c->CopyRow(kCopy, PgParams().Text("a").Bytea("x").Int4(1).Null());
  EXPECT_EQ(again.code(), StatusCode::kAlreadyExists) << again.ToString();
  EXPECT_EQ(c->last_sqlstate(), "23505");
  const Status missing =
      c->CopyRow("COPY no_such_table(id) FROM STDIN (FORMAT binary)", PgParams().Text("b"));
  EXPECT_EQ(missing.code(), StatusCode::kInternal) << missing.ToString();
  EXPECT_EQ(c->last_sqlstate(), "42P01");
  const Status text = c->CopyRow(kCopy, PgParams().TextArray({"x"}));
  EXPECT_EQ(text.code(), StatusCode::kInternal) << text.ToString();
  EXPECT_EQ(QueryInt(*c, "SELECT count(*) FROM copied"), 1);
}

}  // namespace
}  // namespace motiondb
