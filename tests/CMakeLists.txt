# One GoogleTest binary per layer; tests mirror the source tree (tests/engine/x_test.cc tests
# engine/x.cc). A new test file is added to its suite's list below. Tests that need the shared
# corpus skip with a message when it is absent.
find_package(GTest REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
include(GoogleTest)

add_library(motiondb_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cc)
target_include_directories(motiondb_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_test_support PUBLIC GTest::gtest)
target_compile_definitions(motiondb_test_support PRIVATE
  MOTIONDB_DEFAULT_CORPUS_DIR="${MOTIONDB_CORPUS_DIR}"
  MOTIONDB_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIONDB_BIN_DIR="${PROJECT_BINARY_DIR}/bin")

# motiondb_test_suite(NAME LABEL SOURCES file... LIBS lib...): one GoogleTest binary.
function(motiondb_test_suite name label)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE motiondb_test_support GTest::gtest_main ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()

motiondb_test_suite(engine_tests engine SOURCES
  engine/analysis_fast_path_test.cc
  engine/auto_cut_test.cc
  engine/blend_perf_test.cc
  engine/blend_test.cc
  engine/bvh_corpus_test.cc
  engine/bvh_reader_test.cc
  engine/motion_rows_test.cc
  engine/bvh_writer_test.cc
  engine/candidate_embedding_test.cc
  engine/compare_sides_test.cc
  engine/direction_features_test.cc
  engine/energy_test.cc
  engine/grouping_test.cc
  engine/joint_mapping_test.cc
  engine/kinematics_test.cc
  engine/kmeans_test.cc
  engine/mirror_test.cc
  engine/motion_features_test.cc
  engine/numeric_limits_test.cc
  engine/parallel_test.cc
  engine/ranking_test.cc
  engine/retrieval_eval_test.cc
  engine/rhythm_features_test.cc
  engine/rotation_test.cc
  engine/signature_test.cc
  engine/similarity_test.cc
  LIBS motiondb_engine nlohmann_json::nlohmann_json)
# tests/storage mirrors storage/: the shared core at the top, each backend's own in sqlite/ and
# postgres/. Suites parametrised over Backend (storage_fixtures.h) run on both.
motiondb_test_suite(storage_tests storage SOURCES
  storage/candidate_index_test.cc
  storage/connection_pool_test.cc
  storage/content_id_test.cc
  storage/corpus_test.cc
  storage/durability_test.cc
  storage/library_copy_test.cc
  storage/list_query_test.cc
  storage/motion_codec_test.cc
  storage/repository_put_clips_test.cc
  storage/repository_test.cc
  storage/row_codec_test.cc
  storage/signature_codec_test.cc
  storage/source_codec_test.cc
  storage/source_spool_test.cc
  storage/postgres/pg_schema_test.cc
  storage/repository_handles_test.cc
  storage/sqlite/schema_test.cc
  storage/sqlite/sqlite_checkpointer_test.cc
  storage/sqlite/sqlite_handle_test.cc
  storage/sqlite/source_files_test.cc
  storage/sqlite/sqlite_repository_test.cc
  LIBS motiondb_storage)
motiondb_test_suite(server_tests server SOURCES
  server/auth_test.cc
  server/blend_cache_test.cc
  server/clip_bytes_test.cc
  server/clip_handle_test.cc
  server/config_test.cc
  server/service_test.cc
  server/signature_backfill_test.cc
  server/status_mapping_test.cc
  server/text_validation_test.cc
  server/upload_memory_test.cc
  server/tls_test.cc
  server/web_http_test.cc
  server/work_pool_test.cc
  LIBS motiondb_server)
# web_http_test calls the web viewer's HTTP edge with cpp-httplib's client and inflates its
# gzip answers with zlib.
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(SERVER_TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(server_tests PRIVATE PkgConfig::SERVER_TEST_HTTPLIB ZLIB::ZLIB)
# The client's own parts (the CLI's reading of input files).
motiondb_test_suite(client_tests client SOURCES
  client/input_file_test.cc
  LIBS motiondb_client_rpc)
# The search library's tests; some answer through an in-process daemon, hence the server.
motiondb_test_suite(search_tests search SOURCES
  search/ann_index_test.cc
  search/batch_reader_test.cc
  search/clip_store_test.cc
  search/index_dir_test.cc
  search/postgres_ranking_cache_test.cc
  search/ranking_cache_test.cc
  search/similar_search_test.cc
  LIBS motiondb_search motiondb_server)
# Integration tests run the real binaries (motiondbd, motiondb) as child processes.
# bad_request_test holds the SQLite write lock itself (sqlite3).
find_package(SQLite3 REQUIRED)
motiondb_test_suite(integration_tests integration SOURCES
  integration/bad_request_test.cc
  integration/bad_upload_test.cc
  integration/batch_upload_test.cc
  integration/blend_command_test.cc
  integration/clip_handle_test.cc
  integration/corpus_service_test.cc
  integration/crash_restart_test.cc
  integration/daemon_lifecycle_test.cc
  integration/full_disk_test.cc
  integration/load_test.cc
  integration/metrics_test.cc
  integration/numeric_rule_test.cc
  integration/plot_test.cc
  integration/replicas_test.cc
  integration/security_test.cc
  integration/similar_command_test.cc
  integration/large_clip_test.cc
  integration/upload_limits_test.cc
  LIBS motiondb_engine motiondb_proto nlohmann_json::nlohmann_json SQLite::SQLite3)
add_dependencies(integration_tests motiondbd motiondb)
# plot_test reads the PNGs with cairo; metrics_test scrapes /metrics with cpp-httplib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(integration_tests PRIVATE PkgConfig::TEST_CAIRO PkgConfig::TEST_HTTPLIB)
# The Python client package (client/python, assembled in build/python) against the same
# daemon: tests/python/test_client.py. Debian's python3 is used because python3-grpcio
# installs there (a pyenv python3 on PATH may not have it).
find_program(MOTIONDB_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MOTIONDB_SYSTEM_PYTHON)
  find_program(MOTIONDB_SYSTEM_PYTHON python3)
endif()
if(MOTIONDB_SYSTEM_PYTHON AND TARGET motiondb_python)
  add_dependencies(integration_tests motiondb_python)
  set(python_env PYTHONPATH=${MOTIONDB_PYTHON_DIR} MOTIONDB_BIN_DIR=${PROJECT_BINARY_DIR}/bin
    MOTIONDB_CORPUS=${MOTIONDB_CORPUS_DIR} MOTIONDB_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data
    PYTHONDONTWRITEBYTECODE=1)
  add_test(NAME python_client
    COMMAND ${MOTIONDB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_client.py)
  # Exit code 77 means "skipped" (python3-grpcio or the corpus missing).
  set_tests_properties(python_client PROPERTIES LABELS integration SKIP_RETURN_CODE 77
    TIMEOUT 120 ENVIRONMENT "${python_env}")
  # README.md's worked example, extracted from README.md and run against a real daemon
  # (tests/readme/readme_example_test.py), so the README and the program cannot drift apart.
  add_test(NAME readme_example
    COMMAND ${MOTIONDB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme/readme_example_test.py)
  set_tests_properties(readme_example PROPERTIES LABELS integration SKIP_RETURN_CODE 77
    TIMEOUT 900 ENVIRONMENT "${python_env}")
  # Optional: BVH files made by motiondb imported into Blender and into three.js (Node), the
  # joints, frames and world positions compared with the engine's (tests/tools). Each skips
  # (77, with a message) when its tool is not installed. Label "tools".
  add_subdirectory(tools)
  add_dependencies(integration_tests fk_dump)
  foreach(tool blender threejs)
    add_test(NAME ${tool}_import
      COMMAND ${MOTIONDB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/import_check.py
        --tool ${tool} --work-dir ${PROJECT_BINARY_DIR}/tools-${tool})
    set_tests_properties(${tool}_import PROPERTIES LABELS tools SKIP_RETURN_CODE 77
      TIMEOUT 600 ENVIRONMENT "${python_env}")
  endforeach()
endif()

# The web viewer in a real browser (tests/browser/web_viewer_test.py): headless chromium
# against a real motiondbd with the corpus. Part of the default suite; it fails, not skips,
# when chromium, chromedriver or python3-selenium is missing (77 only without the corpus).
if(TARGET motiondbd AND TARGET motiondb AND MOTIONDB_SYSTEM_PYTHON)
  add_test(NAME web_viewer
    COMMAND ${MOTIONDB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/web_viewer_test.py)
  set_tests_properties(web_viewer PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 600
    ENVIRONMENT "MOTIONDB_BIN_DIR=${PROJECT_BINARY_DIR}/bin;MOTIONDB_CORPUS=${MOTIONDB_CORPUS_DIR};MOTIONDB_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data;PYTHONDONTWRITEBYTECODE=1")
endif()

# scripts/tune_ranking.py (the offline weight search) against the engine: the same figures from
# the features eval-retrieval writes (tests/scripts/tune_ranking_test.py).
if(TARGET motiondb AND MOTIONDB_SYSTEM_PYTHON)
  add_test(NAME tune_ranking_script
    COMMAND ${MOTIONDB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/tune_ranking_test.py)
  set_tests_properties(tune_ranking_script PROPERTIES LABELS scripts SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "MOTIONDB_BIN_DIR=${PROJECT_BINARY_DIR}/bin;MOTIONDB_CORPUS=${MOTIONDB_CORPUS_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()

# deploy/ checked as far as this machine allows (tests/deploy/deploy_test.py): the systemd unit
# (systemd-analyze verify), the k8s manifests (parsed, probes and ports matching the config),
# the example configs loaded by the real motiondbd, the Dockerfile's build steps = README's.
find_program(MOTIONDB_DEPLOY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(MOTIONDB_DEPLOY_PYTHON)
  add_test(NAME deploy_files
    COMMAND ${MOTIONDB_DEPLOY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_test.py
      --source ${PROJECT_SOURCE_DIR} --bin-dir ${PROJECT_BINARY_DIR}/bin)
  set_tests_properties(deploy_files PROPERTIES LABELS deploy TIMEOUT 60)
endif()
