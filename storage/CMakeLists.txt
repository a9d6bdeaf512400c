# The repository: an interface the server uses and its SQLite implementation.
file(GLOB STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT STORAGE_SOURCES)
  return()
endif()
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
# libpq (Debian libpq-dev) for the PostgreSQL backend (postgres_repository, pg_*).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
# libzstd (Debian libzstd-dev) for stored clip sources (source_codec).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(motiondb_storage STATIC ${STORAGE_SOURCES})
target_include_directories(motiondb_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_storage PUBLIC motiondb_engine SQLite::SQLite3 OpenSSL::Crypto PkgConfig::LIBPQ PkgConfig::ZSTD
  Threads::Threads)
