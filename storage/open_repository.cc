#include "storage/open_repository.h"

#include "storage/postgres/postgres_repository.h"
#include "storage/sqlite/sqlite_repository.h"

namespace motiondb {

std::string DisplayDatabase(const std::string& db) {
  return IsPostgresUri(db) ? RedactPostgresUri(db) : db;
}

Result<std::unique_ptr<Repository>> OpenRepository(const std::string& db,
                                                   const OpenOptions& options) {
  Result<std::unique_ptr<Repository>> repo = InvalidArgument("no database given");
  if (IsPostgresUri(db)) {
    PostgresOptions pg;
    pg.uri = db;
    pg.connections = options.connections;
    pg.read_only = options.read_only;
    repo = PostgresRepository::Open(pg);
  } else {
    Result<SqliteSynchronous> sync = ParseSqliteSynchronous(options.sqlite_synchronous);
    if (!sync.ok()) return sync.status();
    SqliteOptions sqlite;
    sqlite.path = db;
    sqlite.synchronous = *sync;
    sqlite.reader_connections = options.connections;
    sqlite.read_only = options.read_only;
    sqlite.source_files = options.sqlite_source_files;
    repo = SqliteRepository::Open(sqlite);
  }
  if (!repo.ok()) {
    return Status(repo.status().code(),
                  "database " + DisplayDatabase(db) + ": " + repo.status().message());
  }
  return repo;
}

}  // namespace motiondb
