# motiondb_search: how FindSimilar is answered (docs/search.md): the exact ranking of a small
# library, the candidate index of a large one, its clip store, feature file and paper lists,
# and the filters. Engine and storage only: no gRPC, no proto types.
add_library(motiondb_search STATIC
  ann_index.cc
  batch_reader.cc
  clip_store.cc
  feature_file.cc
  index_dir.cc
  paper_index.cc
  ranking_cache.cc
  similar_search.cc)
target_include_directories(motiondb_search PUBLIC ${PROJECT_SOURCE_DIR})
# liburing (Debian liburing-dev): a re-rank's feature rows in one io_uring submission
# (batch_reader.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBURING REQUIRED IMPORTED_TARGET liburing)
target_link_libraries(motiondb_search PUBLIC motiondb_engine motiondb_storage Threads::Threads
                      PRIVATE PkgConfig::LIBURING)
