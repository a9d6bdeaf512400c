# The repository: the interface the server uses (repository.h), the code both backends share,
# and the SQLite (sqlite/) and PostgreSQL (postgres/) backends.
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
# libpq (Debian libpq-dev) for the PostgreSQL backend (postgres/).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
# libzstd (Debian libzstd-dev) for stored clip sources (source_codec).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(motiondb_storage STATIC
  candidate_store.cc
  clip_encoding.cc
  clip_validation.cc
  content_id.cc
  library_copy.cc
  list_query.cc
  motion_codec.cc
  name_list.cc
  open_repository.cc
  page_token.cc
  paper_query.cc
  repository.cc
  row_codec.cc
  signature_codec.cc
  source_codec.cc
  source_spool.cc
  spare_file.cc
  sql_repository.cc
  postgres/pg_connection.cc
  postgres/pg_schema.cc
  postgres/postgres_repository.cc
  sqlite/schema.cc
  sqlite/sqlite_checkpointer.cc
  sqlite/sqlite_handle.cc
  sqlite/source_files.cc
  sqlite/sqlite_repository.cc)
target_include_directories(motiondb_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_storage PUBLIC motiondb_engine SQLite::SQLite3 OpenSSL::Crypto
  PkgConfig::LIBPQ PkgConfig::ZSTD Threads::Threads)
