# One GoogleTest binary per layer; tests mirror the source tree (tests/engine/x_test.cc tests
# engine/x.cc). Tests that need the shared corpus skip with a message when it is absent.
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

function(motiondb_test_suite name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE motiondb_test_support GTest::gtest_main ${ARGN})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
endfunction()

motiondb_test_suite(engine_tests engine motiondb_engine nlohmann_json::nlohmann_json)
if(TARGET motiondb_storage)
  motiondb_test_suite(storage_tests storage motiondb_storage)
endif()
if(TARGET motiondb_server)
  motiondb_test_suite(server_tests server motiondb_server)
  # The search library's tests; some answer through an in-process daemon, hence the server.
  motiondb_test_suite(search_tests search motiondb_search motiondb_server)
endif()
# Integration tests run the real binaries (motiondbd, motiondb) as child processes.
file(GLOB INTEGRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cc)
if(INTEGRATION_SOURCES AND TARGET motiondbd)
  motiondb_test_suite(integration_tests integration motiondb_engine motiondb_proto
    nlohmann_json::nlohmann_json)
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
endif()

# deploy/ checked as far as this machine allows (tests/deploy/deploy_test.py): the systemd unit
# (systemd-analyze verify), the k8s manifests (parsed, probes and ports matching the config),
# the example configs loaded by the real motiondbd, the Dockerfile's build steps = README's.
if(TARGET motiondbd AND TARGET motiondb)
  find_program(MOTIONDB_DEPLOY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(MOTIONDB_DEPLOY_PYTHON)
    add_test(NAME deploy_files
      COMMAND ${MOTIONDB_DEPLOY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_test.py
        --source ${PROJECT_SOURCE_DIR} --bin-dir ${PROJECT_BINARY_DIR}/bin)
    set_tests_properties(deploy_files PROPERTIES LABELS deploy TIMEOUT 60)
  endif()
endif()
