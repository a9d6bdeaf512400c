# motiondbd: thin gRPC adapters over engine + storage.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
# The metrics endpoint (server/metrics_http.cc); Debian builds cpp-httplib as a shared library.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The web viewer gzips its files once per version (server/web_http.cc).
find_package(ZLIB REQUIRED)
add_library(motiondb_server STATIC
  analysis_handlers.cc
  auth.cc
  batch_upload_handler.cc
  blend_cache.cc
  blend_handler.cc
  clip_bytes.cc
  clip_handle.cc
  clip_handlers.cc
  config.cc
  logging.cc
  metrics.cc
  metrics_http.cc
  poses_handler.cc
  proto_convert.cc
  server.cc
  service_impl.cc
  service_support.cc
  signature_backfill.cc
  similarity_handler.cc
  status_mapping.cc
  stream_watchdog.cc
  upload_memory.cc
  text_validation.cc
  tls.cc
  web_http.cc
  work_pool.cc)
target_include_directories(motiondb_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_server PUBLIC motiondb_engine motiondb_storage motiondb_search
  motiondb_proto
  gRPC::grpc++_reflection spdlog::spdlog nlohmann_json::nlohmann_json)
target_link_libraries(motiondb_server PRIVATE PkgConfig::HTTPLIB ZLIB::ZLIB)
add_executable(motiondbd main.cc)
target_link_libraries(motiondbd PRIVATE motiondb_server CLI11::CLI11)
# The web viewer's pages, found by motiondbd beside its binary (web/CMakeLists.txt).
if(TARGET motiondb_web)
  add_dependencies(motiondbd motiondb_web)
endif()
