// One place that turns the --db setting into a Repository: a "postgresql://" or "postgres://"
// URI opens the PostgreSQL backend (storage/postgres/postgres_repository.h), anything else is a
// SQLite database file path (storage/sqlite/sqlite_repository.h).
#pragma once

#include <memory>
#include <string>

#include "storage/repository.h"

namespace motiondb {

struct OpenOptions {
  std::string sqlite_synchronous = "normal";  // SQLite only: off | normal | full | extra
  int connections = 4;     // SQLite reader connections, or the PostgreSQL pool size
  bool read_only = false;  // every write is kUnavailable
  // SQLite only: large sources as files beside the database (SqliteOptions::source_files).
  bool sqlite_source_files = true;
};

// Opens (creating and migrating as needed) the library named by `db`. Errors name the
// database with any password hidden.
Result<std::unique_ptr<Repository>> OpenRepository(const std::string& db,
                                                   const OpenOptions& options = {});

// `db` as it may be shown in logs and errors (a PostgreSQL URI's password replaced by ***).
std::string DisplayDatabase(const std::string& db);

}  // namespace motiondb
