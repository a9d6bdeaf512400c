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
#pragma once

#include <string>
#include <vector>

#include "engine/signature.h"
#include "storage/sqlite/sqlite_handle.h"

namespace motiondb {

inline constexpr int kSchemaVersion = 5;

// The paper-criterion candidate queries the clip_major indexes exist for (parameters: settings
// key, major key, ec - sigma, ec + sigma). schema_test.cc checks their plans use the indexes.
inline constexpr const char* kPaperByNameSql =
    "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
    "JOIN clips c ON c.id = m.clip_id "
    "WHERE m.settings = ?1 AND m.major_key = ?2 AND m.ec BETWEEN ?3 AND ?4";
inline constexpr const char* kPaperByCanonicalSql =
    "SELECT m.clip_id, c.name, m.ec, m.sigma FROM clip_major m "
    "JOIN clips c ON c.id = m.clip_id "
    "WHERE m.settings = ?1 AND m.canonical_key = ?2 AND m.ec BETWEEN ?3 AND ?4";

// Reads PRAGMA user_version.
Result<int> SchemaVersion(Database& db);

// Applies every migration above the database's version up to kSchemaVersion.
Status Migrate(Database& db);

// The keys clip_major is indexed by: the major group's joint names (or canonical names),
// sorted byte-wise and joined by '\n' (BVH names cannot hold whitespace). The canonical key is
// empty when some major joint has no canonical name.
std::string MajorNameKey(const Signature& signature);
std::string MajorCanonicalKey(const Signature& signature);

}  // namespace motiondb
