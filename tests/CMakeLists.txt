# One GoogleTest binary per layer; tests mirror the source tree (tests/engine/x_test.cc tests
# engine/x.cc). Tests that need the shared corpus skip with a message when it is absent.
find_package(GTest REQUIRED)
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

motiondb_test_suite(engine_tests engine motiondb_engine)
if(TARGET motiondb_storage)
  motiondb_test_suite(storage_tests storage motiondb_storage)
endif()
if(TARGET motiondb_server)
  motiondb_test_suite(server_tests server motiondb_server)
endif()
# Integration tests run the real binaries (motiondbd, motiondb) as child processes.
file(GLOB INTEGRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cc)
if(INTEGRATION_SOURCES AND TARGET motiondbd)
  motiondb_test_suite(integration_tests integration motiondb_engine)
  add_dependencies(integration_tests motiondbd motiondb)
endif()
