# Google Benchmark programs (-DMOTIONDB_BUILD_BENCHMARKS=ON; run all with scripts/bench.sh).
# *_server_benchmark.cc measure a handler path of the service and link the server library.
find_package(benchmark REQUIRED)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cc)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  if(name MATCHES "_server_benchmark$")
    target_link_libraries(${name} PRIVATE motiondb_server benchmark::benchmark)
  else()
    target_link_libraries(${name} PRIVATE motiondb_engine benchmark::benchmark)
  endif()
  target_compile_definitions(${name} PRIVATE MOTIONDB_DEFAULT_CORPUS_DIR="${MOTIONDB_CORPUS_DIR}")
endforeach()

# motiondb-fill: synthetic library for the scale measurements (BENCHMARKS.md "Similarity at
# scale"); needs the storage layer.
if(TARGET motiondb_storage)
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(motiondb-fill ${CMAKE_CURRENT_SOURCE_DIR}/fill_library.cc)
  target_include_directories(motiondb-fill PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(motiondb-fill PRIVATE motiondb_storage CLI11::CLI11)
  target_compile_definitions(motiondb-fill PRIVATE
    MOTIONDB_DEFAULT_CORPUS_DIR="${MOTIONDB_CORPUS_DIR}")
endif()
