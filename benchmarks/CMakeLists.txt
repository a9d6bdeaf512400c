# The benchmark programs (-DMOTIONDB_BUILD_BENCHMARKS=ON; run all with scripts/bench.sh).

# Google Benchmark micro-benchmarks of the engine, and of handler paths of the service
# (*_server_benchmark, linking the server library).
find_package(benchmark REQUIRED)
set(ENGINE_BENCHMARKS
  analyze_benchmark
  auto_cut_benchmark
  blend_benchmark
  bvh_parse_benchmark
  distance_benchmark
  energy_benchmark
  grouping_benchmark
  kinematics_benchmark
  kmeans_benchmark)
set(SERVER_BENCHMARKS
  blend_server_benchmark)
foreach(name ${ENGINE_BENCHMARKS} ${SERVER_BENCHMARKS})
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE MOTIONDB_DEFAULT_CORPUS_DIR="${MOTIONDB_CORPUS_DIR}")
endforeach()
foreach(name ${ENGINE_BENCHMARKS})
  target_link_libraries(${name} PRIVATE motiondb_engine benchmark::benchmark)
endforeach()
foreach(name ${SERVER_BENCHMARKS})
  target_link_libraries(${name} PRIVATE motiondb_server benchmark::benchmark)
endforeach()

# motiondb-fill: synthetic library for the scale measurements (BENCHMARKS.md "Similarity at
# scale"); needs the storage layer.
find_package(CLI11 CONFIG REQUIRED)
add_executable(motiondb-fill fill_library.cc)
target_include_directories(motiondb-fill PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb-fill PRIVATE motiondb_storage CLI11::CLI11)
target_compile_definitions(motiondb-fill PRIVATE MOTIONDB_DEFAULT_CORPUS_DIR="${MOTIONDB_CORPUS_DIR}")

# motiondb-bench: the load tools against a running motiondbd (benchmarks/load): `similar`
# (FindSimilar latency under load) and `upload` (ingest rate).
add_executable(motiondb-bench
  load/main.cc
  load/similar_command.cc
  load/upload_command.cc)
target_include_directories(motiondb-bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb-bench PRIVATE motiondb_client_rpc)
