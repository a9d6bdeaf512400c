# libFuzzer targets (fuzz/README.md). Configure the whole build with clang and coverage
# instrumentation, as scripts/fuzz.sh does:
#   CXX=clang++ cmake -S . -B build-fuzz -DMOTIONDB_FUZZ=ON -DMOTIONDB_BUILD_TESTS=OFF \
#     -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOTIONDB_FUZZ needs clang++ (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

function(motiondb_fuzzer name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

motiondb_fuzzer(bvh_reader_fuzzer motiondb_engine)

if(TARGET motiondb_server)
  motiondb_fuzzer(request_fuzzer motiondb_server)
  target_compile_definitions(request_fuzzer PRIVATE
    MOTIONDB_FUZZ_DEFAULT_PRELOAD="${PROJECT_SOURCE_DIR}/tests/data/blend")
  add_executable(make_request_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_request_seeds.cc)
  target_include_directories(make_request_seeds PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(make_request_seeds PRIVATE motiondb_proto)
endif()
