# The repository: an interface the server uses, with a SQLite (sqlite/) and a PostgreSQL
# (postgres/) implementation.
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
# libpq (Debian libpq-dev) for the PostgreSQL backend (postgres/).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
# libzstd (Debian libzstd-dev) for stored clip sources (source_codec).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(motiondb_storage STATIC
  clip_validation.cc
  content_id.cc
  library_copy.cc
  motion_codec.cc
  open_repository.cc
  page_token.cc
  repository.cc
  signature_codec.cc
  source_codec.cc
  postgres/pg_connection.cc
  postgres/pg_schema.cc
  postgres/postgres_repository.cc
  sqlite/schema.cc
  sqlite/sqlite_checkpointer.cc
  sqlite/sqlite_handle.cc
  sqlite/sqlite_repository.cc)
target_include_directories(motiondb_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_storage PUBLIC motiondb_engine SQLite::SQLite3 OpenSSL::Crypto
  PkgConfig::LIBPQ PkgConfig::ZSTD Threads::Threads)
