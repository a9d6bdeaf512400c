// The PostgreSQL backend of Repository (storage/repository.h), for several motiondbd replicas
// sharing one database.
//
// A fixed pool of libpq connections serves every call; a call borrows one connection for its
// duration. Writes are not serialised in the process: PostgreSQL's row locks order them, so
// replicas (processes) and threads behave alike. Each write is one transaction. PutClip inserts
// the clip row with ON CONFLICT (id) DO NOTHING: two uploads of the same bytes, from two
// threads or two replicas, create one clip and the other sees created=false. Reads that touch
// several tables run in one REPEATABLE READ READ ONLY transaction (one snapshot); the scans
// (ForEachFeatures/ForEachSignature) read through a cursor in batches, on one snapshot,
// without holding the whole result in memory.
//
// Generation() reads a counter that every committed write bumps in its own transaction, so a
// replica sees another replica's changes by comparing one small row.
//
// The candidate-index methods (CountSignatures ... FindPaperSimilarTop, ForEachMajor,
// GetMajors) are implemented: the feature_changes log (schema version 2, pg_schema.h) numbers
// changes in commit order, so each replica can keep its own index and catch up from the shared
// log by seq without missing a change that another replica committed late. DatabasePath() is
// "" (no file to persist an index beside): a replica keeps its index files in a folder of its
// own (SearchOptions::index_dir), named by LibraryId(). The log is pruned below every live
// replica's recorded position (RecordReplicaPosition, PruneFeatureChanges; schema version 4).
//
// Durability: a write that returned ok is committed by PostgreSQL (with the server's
// synchronous_commit, on by default: survives a crash of the server and of motiondbd).
//
// A lost connection (server restart) is reset when it is next borrowed; the call that found it
// broken fails with kUnavailable.
//
// Memory: a stored source of kPgCopySourceBytes or more is sent with COPY in pieces
// (PgConnection::CopyRow), so PutClip holds the source once, not again in libpq's buffer.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "storage/repository.h"

namespace motiondb {

inline constexpr std::size_t kPgCopySourceBytes = std::size_t{4} << 20;

struct PostgresOptions {
  // libpq connection URI ("postgresql://user@host:port/db?...", "postgres://...") or key=value
  // connection string. Passwords belong in PGPASSWORD or ~/.pgpass rather than here.
  std::string uri;
  // The schema holding the library (created if absent); "" = the connection's search_path
  // (normally "public"). Several libraries can share one database in different schemas.
  std::string schema;
  int connections = 4;     // pool size, 1..64
  bool read_only = false;  // every transaction read-only; writes are kUnavailable
};

class PostgresRepository {
 public:
  // Connects the pool, creates the schema and migrates it (once, even when several processes
  // open at the same time). kInvalidArgument for bad options, kUnavailable when the server
  // cannot be reached, kFailedPrecondition when the stored schema is newer than this build's.
  static Result<std::unique_ptr<Repository>> Open(const PostgresOptions& options);
};

// True when `db` names a PostgreSQL database ("postgresql://" or "postgres://" URI).
bool IsPostgresUri(std::string_view db);

// The URI with any password replaced by "***", for logs and error messages.
std::string RedactPostgresUri(std::string_view uri);

}  // namespace motiondb
