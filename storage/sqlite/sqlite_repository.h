// The SQLite backend of Repository (storage/repository.h).
//
// One database file in WAL mode with foreign keys on. One writer connection guarded by a mutex
// serialises every write; a small pool of reader connections serves reads concurrently (WAL
// readers see the last committed transaction and never block the writer). The schema is
// versioned with PRAGMA user_version and migrated forward on Open, each migration in its own
// transaction (schema.h).
//
// Durability: a write that returned ok is committed. With synchronous=NORMAL (the default) in
// WAL mode a committed transaction survives a crash or SIGKILL of the process, because the WAL
// is written before commit returns; it may be lost on power loss or an OS crash (the WAL is not
// fsynced on every commit). synchronous=FULL also survives power loss, at the cost of one fsync
// per commit.
//
// Connection settings, chosen for ingest (docs/storage.md): new files get 16 KiB pages (a
// small clip's rows and blobs take ~3 pages instead of ~9, and the WAL and its checkpoint cost
// syscalls per page); the writer keeps a 16 MiB page cache and its temporary files (statement
// and savepoint journals) in memory. None of them changes what a crash may lose.
#pragma once

#include <memory>
#include <string>

#include "storage/repository.h"

namespace motiondb {

// Settings of the connections (tests read them back).
inline constexpr int kNewLibraryPageSize = 16384;  // bytes; an existing file keeps its own
inline constexpr int kWriterCacheKiB = 16384;      // the writer's page cache (16 MiB)

enum class SqliteSynchronous { kOff, kNormal, kFull, kExtra };
const char* SqliteSynchronousName(SqliteSynchronous s);  // "off" | "normal" | "full" | "extra"
Result<SqliteSynchronous> ParseSqliteSynchronous(std::string_view s);

struct SqliteOptions {
  std::string path;  // database file; created if absent (unless read_only)
  SqliteSynchronous synchronous = SqliteSynchronous::kNormal;
  int reader_connections = 4;  // >= 1
  int busy_timeout_ms = 5000;  // how long a connection waits for a lock before kUnavailable
  bool read_only = false;      // open existing file read-only; every write is kUnavailable
  // Sources of kSourceFileMinBytes or more go to files beside the database, in
  // `<path>.sources/` (sqlite/source_files.h); false keeps every source in its row, so the
  // library is one file (motiondb-admin export). Either way both kinds are read.
  bool source_files = true;
};

class SqliteRepository {
 public:
  // Opens (creating and migrating as needed) the database. kInvalidArgument for bad options,
  // kUnavailable when the file cannot be opened, kFailedPrecondition when the file's schema is
  // newer than this build knows.
  static Result<std::unique_ptr<Repository>> Open(const SqliteOptions& options);
};

}  // namespace motiondb
