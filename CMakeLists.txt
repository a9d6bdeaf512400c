cmake_minimum_required(VERSION 3.25)
# RelWithDebInfo (the default below) with line tables only (-g1): file:line in sanitizer reports,
# backtraces and perf, at about a third less compile time than full -g on this code's gRPC and
# protobuf headers (CI builds the tree twice). Set CMAKE_CXX_FLAGS_RELWITHDEBINFO for full -g.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags for RelWithDebInfo builds")
project(motiondb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MOTIONDB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MOTIONDB_BUILD_BENCHMARKS "Build the benchmark programs in benchmarks/" OFF)
option(MOTIONDB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# Where the shared test corpus lives; tests skip with a message when it is absent.
set(MOTIONDB_CORPUS_DIR "${PROJECT_SOURCE_DIR}/../shared/corpus" CACHE PATH "BVH test corpus")

# Developers' rebuilds (several worktrees, sanitizer builds) reuse objects through ccache when it
# is installed; a clean CI machine without it builds as before.
find_program(MOTIONDB_CCACHE ccache)
if(MOTIONDB_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MOTIONDB_CCACHE})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(MOTIONDB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)

add_subdirectory(engine)
add_subdirectory(proto)
add_subdirectory(storage)
add_subdirectory(search)
add_subdirectory(web)
add_subdirectory(server)
add_subdirectory(client)

if(MOTIONDB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOTIONDB_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# libFuzzer targets (fuzz/README.md, scripts/fuzz.sh); needs clang.
option(MOTIONDB_FUZZ "Build the libFuzzer targets in fuzz/" OFF)
if(MOTIONDB_FUZZ)
  add_subdirectory(fuzz)
endif()
