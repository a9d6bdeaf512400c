// The SQLite schema and its migrations.
//
// The schema version is PRAGMA user_version. Migrations are applied in order, each in its own
// IMMEDIATE transaction together with the user_version bump, so a crash mid-migration leaves
// the previous version intact. A database whose version is newer than kSchemaVersion is
// refused (kFailedPrecondition): an old build must not write to a newer layout.
//
// Version history (tests/storage/schema_test.cc pins version 1 with a fixture):
//   1  meta, skeletons, clips, clip_tags, clip_sources, clip_motion, signatures,
//      signature_features, clip_major (major_key, ec, sigma) + index (settings, major_key, ec).
//   2  clip_major.canonical_key (the major set by canonical joint names, NULL when a major
//      joint has none) + index (settings, canonical_key, ec), backfilled from stored
//      signatures, for cross-rig paper queries.
//   3  clips.reader_version (kBvhReaderVersion that parsed the clip; NULL for older rows).
//   4  feature_changes(seq, settings, clip_id), appended by triggers on every insert, update
//      and delete of signature_features (also the ON DELETE CASCADE of a clip), so an index
//      kept outside the database can catch up without scanning.
//   5  clip_sources.codec (storage/source_codec.h: 0 raw, 1 zstd); existing rows stay raw.
//   6  drops the indexes clip_major_by_settings and signature_features_by_clip: the primary
//      keys answer the same lookups, and each new clip no longer writes their rows.
//   7  no DDL: new clips have no clip_motion row (GetClipData parses their source again;
//      rows written before are read as they are). The version makes an older build, which
//      would find no motion for them, refuse the library.
#pragma once

#include <string>
#include <vector>

#include "engine/signature.h"
#include "storage/sqlite/sqlite_handle.h"

namespace motiondb {

inline constexpr int kSchemaVersion = 8;

// Reads PRAGMA user_version.
Result<int> SchemaVersion(Database& db);

// Applies every migration above the database's version up to kSchemaVersion.
Status Migrate(Database& db);

}  // namespace motiondb
