#include "storage/postgres/pg_schema.h"

#include <string>

namespace motiondb {

namespace {

// An arbitrary constant naming motiondb's migration lock among the cluster's advisory locks.
constexpr const char* kMigrationLockSql = "SELECT pg_advisory_xact_lock(7405632918347)";

constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE meta(
  key text COLLATE "C" PRIMARY KEY,
  value bytea NOT NULL
);

CREATE TABLE skeletons(
  id text COLLATE "C" PRIMARY KEY CHECK (length(id) = 64),  -- SHA-256 of hierarchy
  hierarchy bytea NOT NULL,                                 -- motion_codec.h hierarchy blob
  joint_count integer NOT NULL CHECK (joint_count >= 0),
  channel_count integer NOT NULL CHECK (channel_count >= 0),
  rig bytea NOT NULL,                                       -- JointMapping::rig
  canonical bytea NOT NULL                                  -- JointMapping::canonical
);

CREATE TABLE clips(
  id text COLLATE "C" PRIMARY KEY CHECK (length(id) = 64),  -- SHA-256 of the uploaded bytes
  name bytea NOT NULL CHECK (length(name) BETWEEN 1 AND 1024),
  skeleton_id text COLLATE "C" NOT NULL REFERENCES skeletons(id),
  frames integer NOT NULL CHECK (frames >= 0),
  frame_time float8 NOT NULL,
  joint_count integer NOT NULL,
  channel_count integer NOT NULL,
  byte_size bigint NOT NULL,
  created_unix_ms bigint NOT NULL,
  signature_settings text COLLATE "C" NOT NULL,   -- settings of the signature PutClip stored
  parent_ids text COLLATE "C",                    -- NULL, or ids joined by ',' (not keys)
  parameters_json bytea,                          -- provenance parameters, verbatim
  reader_version integer                          -- kBvhReaderVersion that parsed the clip
);
CREATE INDEX clips_by_name ON clips(name, id);
CREATE INDEX clips_by_skeleton ON clips(skeleton_id);

CREATE TABLE clip_tags(
  clip_id text COLLATE "C" NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  key text COLLATE "C" NOT NULL CHECK (length(key) BETWEEN 1 AND 64),
  value bytea NOT NULL CHECK (length(value) <= 256),
  PRIMARY KEY (clip_id, key)
);
CREATE INDEX clip_tags_by_value ON clip_tags(key, value, clip_id);

CREATE TABLE clip_sources(
  clip_id text COLLATE "C" PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
  bytes bytea NOT NULL
);
ALTER TABLE clip_sources ALTER COLUMN bytes SET STORAGE EXTERNAL;

CREATE TABLE clip_motion(
  clip_id text COLLATE "C" PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
  data bytea NOT NULL                             -- motion_codec.h motion blob
);

CREATE TABLE signatures(
  clip_id text COLLATE "C" NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  settings text COLLATE "C" NOT NULL,             -- SignatureSettings::Key()
  engine_version text NOT NULL,                   -- MOTIONDB_VERSION that computed it
  data bytea NOT NULL,                            -- signature_codec.h blob
  PRIMARY KEY (clip_id, settings)
);

CREATE TABLE signature_features(
  settings text COLLATE "C" NOT NULL,
  clip_id text COLLATE "C" NOT NULL,
  features bytea NOT NULL,                        -- little-endian float64 array
  PRIMARY KEY (settings, clip_id),
  FOREIGN KEY (clip_id, settings) REFERENCES signatures(clip_id, settings) ON DELETE CASCADE
);
CREATE INDEX signature_features_by_clip ON signature_features(clip_id, settings);

-- NaN compares equal to itself in PostgreSQL, so it is excluded explicitly.
CREATE TABLE clip_major(
  clip_id text COLLATE "C" NOT NULL,
  settings text COLLATE "C" NOT NULL,
  major_key bytea NOT NULL,                       -- MajorNameKey
  major_count integer NOT NULL CHECK (major_count >= 1),
  ec float8 NOT NULL CHECK (ec <> 'NaN'),         -- EC of cluster 0
  sigma float8 NOT NULL CHECK (sigma >= 0 AND sigma <> 'NaN'),
  canonical_key bytea,                            -- MajorCanonicalKey, NULL when unmapped
  PRIMARY KEY (clip_id, settings),
  FOREIGN KEY (clip_id, settings) REFERENCES signatures(clip_id, settings) ON DELETE CASCADE
);
CREATE INDEX clip_major_lookup ON clip_major(settings, major_key, ec);
CREATE INDEX clip_major_canonical ON clip_major(settings, canonical_key, ec);
CREATE INDEX clip_major_by_settings ON clip_major(settings, clip_id);

CREATE TABLE library_generation(
  singleton boolean PRIMARY KEY DEFAULT true CHECK (singleton),
  value bigint NOT NULL
);
INSERT INTO library_generation(value) VALUES (0);
)sql";

// The log of signature_features changes for a candidate index kept outside the database
// (search/ann_index.h), as in the SQLite schema v4: every insert, update and delete of a row
// appends (seq, settings, clip_id), whoever the writer is.
//
// The catch: a reader remembers the last seq it applied and later asks for the changes after
// it. A plain bigserial default takes its value when the row is inserted, but transactions
// commit in another order, so a change could become visible with a seq below one a reader has
// already passed, and be skipped forever. Here seq values are handed out in commit order
// instead: the trigger is deferred to commit time and first locks the library_generation row
// (which every write of the repository also updates), so no two logging transactions are
// between taking a seq and committing at once, and a transaction releases that lock only after
// its commit is visible. Hence any snapshot that shows seq s shows every seq below s that will
// ever exist (a rolled-back transaction leaves a gap, never a late arrival).
constexpr const char* kSchemaV2 = R"sql(
CREATE TABLE feature_changes(
  seq bigserial PRIMARY KEY,
  settings text COLLATE "C" NOT NULL,
  clip_id text COLLATE "C" NOT NULL
);
CREATE INDEX feature_changes_by_settings ON feature_changes(settings, seq);

CREATE FUNCTION motiondb_log_feature_change() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  PERFORM 1 FROM library_generation FOR UPDATE;  -- seq in commit order (see pg_schema.cc)
  IF TG_OP = 'DELETE' THEN
    INSERT INTO feature_changes(settings, clip_id) VALUES (OLD.settings, OLD.clip_id);
  ELSE
    INSERT INTO feature_changes(settings, clip_id) VALUES (NEW.settings, NEW.clip_id);
  END IF;
  RETURN NULL;
END
$$;

CREATE CONSTRAINT TRIGGER feature_changes_log
  AFTER INSERT OR UPDATE OR DELETE ON signature_features
  DEFERRABLE INITIALLY DEFERRED
  FOR EACH ROW EXECUTE FUNCTION motiondb_log_feature_change();
)sql";

// How each clip_sources row is stored (source_codec.h); rows written before stay raw (0).
// No CHECK: PostgreSQL would scan the whole table to validate it; the reader checks the value
// (CheckSourceCodec), and a constant default makes this ALTER a catalog change only.
constexpr const char* kSchemaV3 = R"sql(
ALTER TABLE clip_sources ADD COLUMN codec smallint NOT NULL DEFAULT 0;
)sql";

// Pruning the change log (search/ranking_cache.h): every replica keeping a candidate index
// records the seq it would resume from after a restart (its snapshot's, or its in-memory
// index's) and refreshes updated_at while it lives; changes at or below the smallest position
// of the replicas refreshed within the stale timeout are deleted, and `through` records how
// far, so a replica resuming below it knows changes are missing and rebuilds. Pruning and
// reading the log both read `through` with the rows (pruning under its row lock, readers in
// one snapshot), so a reader either sees the rows or sees them gone.
constexpr const char* kSchemaV4 = R"sql(
CREATE TABLE replica_positions(
  replica text COLLATE "C" PRIMARY KEY,
  seq bigint NOT NULL CHECK (seq >= 0),
  updated_at timestamptz NOT NULL DEFAULT now()
);
CREATE TABLE feature_changes_pruned(
  singleton boolean PRIMARY KEY DEFAULT true CHECK (singleton),
  through bigint NOT NULL CHECK (through >= 0)
);
INSERT INTO feature_changes_pruned(through) VALUES (0);
)sql";

// As SQLite's version 6: two indexes that repeated a primary key's columns in the other order,
// a random-place row each for every new clip; the primary keys serve their lookups (the
// foreign-key actions of a deleted signature, GetMajors), and ForEachMajor reads a settings'
// rows in any order.
constexpr const char* kSchemaV5 = R"sql(
DROP INDEX IF EXISTS clip_major_by_settings;
DROP INDEX IF EXISTS signature_features_by_clip;
)sql";

// As SQLite's version 7: no DDL, the version marks which rows new clips write.
constexpr const char* kSchemaV6 = "SELECT 1";

struct Migration {
  int version;      // the version the database has after this migration
  const char* sql;  // constant DDL
};

constexpr Migration kMigrations[] = {
    {1, kSchemaV1}, {2, kSchemaV2}, {3, kSchemaV3}, {4, kSchemaV4}, {5, kSchemaV5}, {6, kSchemaV6},
};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kPgSchemaVersion);

}  // namespace

Result<int> PgSchemaVersion(PgConnection& conn) {
  Result<PgResult> exists = conn.Exec(
      "SELECT count(*) FROM pg_catalog.pg_tables "
      "WHERE schemaname = current_schema() AND tablename = 'schema_version'");
  if (!exists.ok()) return exists.status();
  if (exists->Int(0, 0) == 0) return 0;
  Result<PgResult> v = conn.Exec("SELECT coalesce(max(version), 0) FROM schema_version");
  if (!v.ok()) return v.status();
  return static_cast<int>(v->Int(0, 0));
}

Status PgMigrate(PgConnection& conn) {
  for (const Migration& m : kMigrations) {
    Result<PgTransaction> tx = PgTransaction::Begin(conn);
    if (!tx.ok()) return tx.status();
    // Serialises migrating processes; re-read the version under the lock.
    MOTIONDB_RETURN_IF_ERROR(conn.Run(kMigrationLockSql));
    MOTIONDB_RETURN_IF_ERROR(
        conn.Run("CREATE TABLE IF NOT EXISTS schema_version(version integer NOT NULL)"));
    Result<int> now = PgSchemaVersion(conn);
    if (!now.ok()) return now.status();
    if (*now > kPgSchemaVersion) {
      return FailedPrecondition("PostgreSQL schema version " + std::to_string(*now) +
                                " is newer than this build's " + std::to_string(kPgSchemaVersion) +
                                "; use a newer motiondb");
    }
    if (*now >= m.version) {
      MOTIONDB_RETURN_IF_ERROR(tx->Commit());
      continue;
    }
    Status s = conn.Run(m.sql);
    if (!s.ok()) {
      return Status(s.code(), "migrating PostgreSQL schema to version " +
                                  std::to_string(m.version) + ": " + s.message());
    }
    MOTIONDB_RETURN_IF_ERROR(conn.Run("DELETE FROM schema_version"));
    Result<PgResult> bump =
        conn.Exec("INSERT INTO schema_version(version) VALUES ($1)", PgParams().Int4(m.version));
    if (!bump.ok()) return bump.status();
    MOTIONDB_RETURN_IF_ERROR(tx->Commit());
  }
  return Status::Ok();
}

}  // namespace motiondb
