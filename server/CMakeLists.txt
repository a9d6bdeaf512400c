# motiondbd: thin gRPC adapters over engine + storage.
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
if(NOT SERVER_SOURCES OR NOT TARGET motiondb_proto OR NOT TARGET motiondb_search)
  return()
endif()
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
# The metrics endpoint (server/metrics_http.cc); Debian builds cpp-httplib as a shared library.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(motiondb_server STATIC ${SERVER_SOURCES})
target_include_directories(motiondb_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_server PUBLIC motiondb_engine motiondb_storage motiondb_search
  motiondb_proto
  gRPC::grpc++_reflection spdlog::spdlog nlohmann_json::nlohmann_json)
target_link_libraries(motiondb_server PRIVATE PkgConfig::HTTPLIB)
add_executable(motiondbd ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(motiondbd PRIVATE motiondb_server CLI11::CLI11)
