# motiondb: the command-line client. Local commands use the engine; remote ones (rpc_*.cc and
# the *_command.cc files that talk to motiondbd) use the generated gRPC stubs.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # motiondb plot (client/plot/*.cc)

# The connection to motiondbd (options, channel, credentials, errors), batch uploads and the
# reading of input files, shared by motiondb and by the load tools in benchmarks/load
# (motiondb-bench).
add_library(motiondb_client_rpc STATIC
  global_options.cc
  input_file.cc
  rpc_batch_upload.cc
  rpc_client.cc)
target_include_directories(motiondb_client_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_client_rpc PUBLIC motiondb_engine motiondb_proto CLI11::CLI11
  nlohmann_json::nlohmann_json Threads::Threads)

add_executable(motiondb
  analysis_flags.cc
  analyze_command.cc
  blend_command.cc
  commands.cc
  delete_command.cc
  download_command.cc
  eval_retrieval_command.cc
  health_command.cc
  list_command.cc
  main.cc
  plot/plot_blend.cc
  plot/plot_canvas.cc
  plot/plot_command.cc
  plot/plot_energy.cc
  plot/plot_skeleton.cc
  recommend_command.cc
  rpc_blend.cc
  show_command.cc
  signature_report.cc
  similar_command.cc
  stats_command.cc
  upload_command.cc)
target_include_directories(motiondb PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb PRIVATE motiondb_client_rpc PkgConfig::CAIRO)
# motiondb-admin (client/admin): copy/export/import of a library between backends.
add_subdirectory(admin)
