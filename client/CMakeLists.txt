# motiondb: the command-line client. Local commands use the engine; remote ones (rpc_*.cc and
# the *_command.cc files that talk to motiondbd) use the generated gRPC stubs.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # motiondb plot (client/plot/*.cc)
file(GLOB CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/plot/*.cc)
add_executable(motiondb ${CLIENT_SOURCES})
target_include_directories(motiondb PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb PRIVATE motiondb_engine motiondb_proto CLI11::CLI11
  nlohmann_json::nlohmann_json Threads::Threads PkgConfig::CAIRO)
target_compile_definitions(motiondb PRIVATE MOTIONDB_HAVE_RPC=1)
# motiondb-admin (client/admin): copy/export/import of a library between backends.
add_subdirectory(admin)
