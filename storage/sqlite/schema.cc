#include "storage/sqlite/schema.h"

#include <algorithm>

#include "storage/paper_query.h"
#include "storage/signature_codec.h"

namespace motiondb {

namespace {

// Version 1. Text ids are lowercase hex SHA-256. STRICT tables so a wrong type is an error.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE meta(
  key TEXT PRIMARY KEY,
  value BLOB NOT NULL
) STRICT;

CREATE TABLE skeletons(
  id TEXT PRIMARY KEY CHECK(length(id) = 64),   -- SHA-256 of hierarchy
  hierarchy BLOB NOT NULL,                      -- motion_codec.h hierarchy blob
  joint_count INTEGER NOT NULL CHECK(joint_count >= 0),
  channel_count INTEGER NOT NULL CHECK(channel_count >= 0),
  rig TEXT NOT NULL,                            -- JointMapping::rig
  canonical BLOB NOT NULL                       -- JointMapping::canonical, u32 n + strings
) STRICT;

CREATE TABLE clips(
  id TEXT PRIMARY KEY CHECK(length(id) = 64),   -- SHA-256 of the uploaded bytes
  name TEXT NOT NULL CHECK(length(CAST(name AS BLOB)) BETWEEN 1 AND 1024),
  skeleton_id TEXT NOT NULL REFERENCES skeletons(id),
  frames INTEGER NOT NULL CHECK(frames >= 0),
  frame_time REAL NOT NULL,
  joint_count INTEGER NOT NULL,
  channel_count INTEGER NOT NULL,
  byte_size INTEGER NOT NULL,
  created_unix_ms INTEGER NOT NULL,
  signature_settings TEXT NOT NULL,             -- settings of the signature PutClip stored
  parent_ids TEXT,                              -- NULL, or ids joined by ',' (not keys)
  parameters_json TEXT                          -- provenance parameters, verbatim
) STRICT;
CREATE INDEX clips_by_name ON clips(name, id);
CREATE INDEX clips_by_skeleton ON clips(skeleton_id);

CREATE TABLE clip_tags(
  clip_id TEXT NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  key TEXT NOT NULL CHECK(length(key) BETWEEN 1 AND 64),
  value TEXT NOT NULL CHECK(length(CAST(value AS BLOB)) <= 256),
  PRIMARY KEY(clip_id, key)
) STRICT, WITHOUT ROWID;
CREATE INDEX clip_tags_by_value ON clip_tags(key, value, clip_id);

-- A rowid table so the bytes can be streamed with sqlite3_blob_open.
CREATE TABLE clip_sources(
  clip_id TEXT NOT NULL UNIQUE REFERENCES clips(id) ON DELETE CASCADE,
  bytes BLOB NOT NULL
) STRICT;

CREATE TABLE clip_motion(
  clip_id TEXT PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
  data BLOB NOT NULL                            -- motion_codec.h motion blob
) STRICT;

CREATE TABLE signatures(
  clip_id TEXT NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  settings TEXT NOT NULL,                       -- SignatureSettings::Key()
  engine_version TEXT NOT NULL,                 -- MOTIONDB_VERSION that computed it
  data BLOB NOT NULL,                           -- signature_codec.h blob
  PRIMARY KEY(clip_id, settings)
) STRICT;

CREATE TABLE signature_features(
  settings TEXT NOT NULL,
  clip_id TEXT NOT NULL,
  features BLOB NOT NULL,                       -- little-endian float64 array
  PRIMARY KEY(settings, clip_id),
  FOREIGN KEY(clip_id, settings) REFERENCES signatures(clip_id, settings) ON DELETE CASCADE
) STRICT;

CREATE TABLE clip_major(
  clip_id TEXT NOT NULL,
  settings TEXT NOT NULL,
  major_key TEXT NOT NULL,                      -- MajorNameKey
  major_count INTEGER NOT NULL CHECK(major_count >= 1),
  ec REAL NOT NULL,                             -- EC of cluster 0
  sigma REAL NOT NULL CHECK(sigma >= 0),        -- its population standard deviation
  PRIMARY KEY(clip_id, settings),
  FOREIGN KEY(clip_id, settings) REFERENCES signatures(clip_id, settings) ON DELETE CASCADE
) STRICT;
CREATE INDEX clip_major_lookup ON clip_major(settings, major_key, ec);
CREATE INDEX clip_major_by_settings ON clip_major(settings, clip_id);
CREATE INDEX signature_features_by_clip ON signature_features(clip_id, settings);
)sql";

Status MigrateToV1(Database& db) { return db.Exec(kSchemaV1); }

Status MigrateToV2(Database& db) {
  MOTIONDB_RETURN_IF_ERROR(
      db.Exec("ALTER TABLE clip_major ADD COLUMN canonical_key TEXT;"
              "CREATE INDEX clip_major_canonical ON clip_major(settings, canonical_key, ec);"));
  // Backfill from the stored signatures: the canonical names live inside the blobs.
  Result<Statement> select = db.Prepare(
      "SELECT m.clip_id, m.settings, s.data FROM clip_major m "
      "JOIN signatures s ON s.clip_id = m.clip_id AND s.settings = m.settings");
  if (!select.ok()) return select.status();
  Result<Statement> update =
      db.Prepare("UPDATE clip_major SET canonical_key = ?3 WHERE clip_id = ?1 AND settings = ?2");
  if (!update.ok()) return update.status();
  for (;;) {
    Result<bool> row = select->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    Result<Signature> sig = DecodeSignature(select->Blob(2));
    if (!sig.ok()) return sig.status();
    const std::string key = MajorCanonicalKey(*sig);
    const std::string clip_id(select->Text(0));
    const std::string settings(select->Text(1));
    update->BindText(1, clip_id).BindText(2, settings);
    if (key.empty()) {
      update->BindNull(3);
    } else {
      update->BindText(3, key);
    }
    MOTIONDB_RETURN_IF_ERROR(update->Run());
    update->Reset();
  }
  return Status::Ok();
}

Status MigrateToV3(Database& db) {
  return db.Exec("ALTER TABLE clips ADD COLUMN reader_version INTEGER");
}

// A log of signature_features rows added and removed, kept by triggers so every writer (this
// build, an older one, a bulk loader) records its changes. A candidate index persisted outside
// the database (search/ann_index.h) remembers the last seq it covers and replays the rest.
// The log holds no features: the index re-reads the row (absent = removed).
Status MigrateToV4(Database& db) {
  return db.Exec(R"sql(
CREATE TABLE feature_changes(
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  settings TEXT NOT NULL,
  clip_id TEXT NOT NULL
) STRICT;
CREATE INDEX feature_changes_by_settings ON feature_changes(settings, seq);
CREATE TRIGGER feature_changes_insert AFTER INSERT ON signature_features BEGIN
  INSERT INTO feature_changes(settings, clip_id) VALUES(NEW.settings, NEW.clip_id);
END;
CREATE TRIGGER feature_changes_delete AFTER DELETE ON signature_features BEGIN
  INSERT INTO feature_changes(settings, clip_id) VALUES(OLD.settings, OLD.clip_id);
END;
CREATE TRIGGER feature_changes_update AFTER UPDATE ON signature_features BEGIN
  INSERT INTO feature_changes(settings, clip_id) VALUES(NEW.settings, NEW.clip_id);
END;
)sql");
}

// How each clip_sources row is stored (source_codec.h). Rows written before stay raw (0).
// No CHECK: SQLite tests an added column's CHECK against every existing row, which reads every
// stored source (minutes on a large library, before the daemon serves); the reader checks the
// value instead (CheckSourceCodec).
Status MigrateToV5(Database& db) {
  return db.Exec("ALTER TABLE clip_sources ADD COLUMN codec INTEGER NOT NULL DEFAULT 0");
}

// Two indexes that repeated a primary key's columns in the other order. Every new clip wrote
// a row at a random place in each (its id leads or follows the settings), 6-8 % of a small
// clip's ingest CPU. What they served, the primary keys serve: the foreign-key actions of a
// deleted signature find its signature_features row by (settings, clip_id), GetMajors reads
// clip_major by (clip_id, settings), and ForEachMajor reads a settings' rows in any order.
Status MigrateToV6(Database& db) {
  return db.Exec(
      "DROP INDEX IF EXISTS clip_major_by_settings;"
      "DROP INDEX IF EXISTS signature_features_by_clip;");
}

// No DDL (schema.h): what changes is which rows new clips write.
Status MigrateToV7(Database&) { return Status::Ok(); }

// No DDL either: from version 8 a clip_sources row may have codec 2 (SourceCodec::kFile), its
// bytes in a file beside the library (source_files.h), which a build before would not find.
Status MigrateToV8(Database&) { return Status::Ok(); }

struct Migration {
  int version;  // the version the database has after this migration
  Status (*apply)(Database&);
};

constexpr Migration kMigrations[] = {
    {1, MigrateToV1}, {2, MigrateToV2}, {3, MigrateToV3}, {4, MigrateToV4},
    {5, MigrateToV5}, {6, MigrateToV6}, {7, MigrateToV7}, {8, MigrateToV8},
};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kSchemaVersion);

}  // namespace

Result<int> SchemaVersion(Database& db) {
  Result<Statement> st = db.Prepare("PRAGMA user_version");
  if (!st.ok()) return st.status();
  Result<bool> row = st->Step();
  if (!row.ok()) return row.status();
  if (!*row) return Internal("PRAGMA user_version returned no row");
  return static_cast<int>(st->Int(0));
}

Status Migrate(Database& db) {
  Result<int> current = SchemaVersion(db);
  if (!current.ok()) return current.status();
  if (*current > kSchemaVersion) {
    return FailedPrecondition("database schema version " + std::to_string(*current) +
                              " is newer than this build's " + std::to_string(kSchemaVersion) +
                              "; use a newer motiondb");
  }
  for (const Migration& m : kMigrations) {
    if (m.version <= *current) continue;
    Result<Transaction> tx = Transaction::Begin(db, Transaction::Mode::kImmediate);
    if (!tx.ok()) return tx.status();
    // Re-check under the write lock: another process may have migrated meanwhile.
    Result<int> now = SchemaVersion(db);
    if (!now.ok()) return now.status();
    if (*now >= m.version) continue;
    Status s = m.apply(db);
    if (!s.ok()) {
      return Status(s.code(), "migrating schema to version " + std::to_string(m.version) + ": " +
                                  s.message());
    }
    // PRAGMA takes no bound parameters; the value is a compile-time integer.
    const std::string pragma = "PRAGMA user_version = " + std::to_string(m.version);
    MOTIONDB_RETURN_IF_ERROR(db.Exec(pragma.c_str()));
    MOTIONDB_RETURN_IF_ERROR(tx->Commit());
  }
  return Status::Ok();
}

}  // namespace motiondb
