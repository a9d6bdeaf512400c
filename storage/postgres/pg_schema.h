// The PostgreSQL schema and its migrations.
//
// The version is the single row of table schema_version. Migrations run in order, each in its
// own transaction together with the version bump, under a transaction-scoped advisory lock, so
// several motiondbd replicas starting at once migrate exactly once and a crash mid-migration
// leaves the previous version intact (PostgreSQL DDL is transactional). A database whose
// version is newer than kPgSchemaVersion is refused (kFailedPrecondition).
//
// Semantics are those of the SQLite schema (storage/sqlite/schema.h) at its version 7, with two
// PostgreSQL-specific choices:
// - Names, tag values, provenance parameters, rig names and major keys are bytea, because the
//   repository accepts any bytes but NUL there and a UTF8 database rejects invalid UTF-8 in
//   text; bytea also compares byte-wise, which is the order ListClips promises.
// - Ids and settings keys are ASCII text with COLLATE "C" (byte-wise order whatever the
//   database's locale).
//
// Version history:
//   1  meta, skeletons, clips, clip_tags, clip_sources (bytes stored uncompressed so a chunked
//      read fetches only its TOAST chunks), clip_motion, signatures, signature_features,
//      clip_major (major_key, canonical_key, ec, sigma) with the paper indexes
//      (settings, major_key, ec) and (settings, canonical_key, ec), and library_generation
//      (one counter bumped by every write, read by replicas to see each other's changes).
//   2  feature_changes(seq, settings, clip_id), appended at commit by a deferred trigger on
//      signature_features, with seq values in commit order (pg_schema.cc says how), for the
//      candidate index (search/ann_index.h) of each replica to catch up from.
//   3  clip_sources.codec (storage/source_codec.h: 0 raw, 1 zstd), as SQLite's version 5;
//      existing rows stay raw.
//   4  replica_positions(replica, seq, updated_at), where each replica records the change it
//      needs the log from, and feature_changes_pruned(through), the last seq deleted from
//      feature_changes: the log is pruned below every live replica's position
//      (CandidateStore::PruneFeatureChanges), and a replica whose position was pruned past
//      rebuilds its index.
//   5  drops the indexes clip_major_by_settings and signature_features_by_clip, as SQLite's
//      version 6: the primary keys answer the same lookups.
//   6  no DDL, as SQLite's version 7: new clips have no clip_motion row (their source is
//      parsed again), and the version makes an older build refuse the library.
#pragma once

#include "storage/postgres/pg_connection.h"

namespace motiondb {

inline constexpr int kPgSchemaVersion = 6;

// The schema version of the current search_path's library (0 = no motiondb tables yet).
Result<int> PgSchemaVersion(PgConnection& conn);

// Applies every migration above the stored version up to kPgSchemaVersion.
Status PgMigrate(PgConnection& conn);

}  // namespace motiondb
