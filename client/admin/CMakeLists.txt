# motiondb-admin: maintenance on the database itself (links storage, not gRPC).
find_package(CLI11 CONFIG REQUIRED)
add_executable(motiondb-admin ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(motiondb-admin PRIVATE motiondb_storage CLI11::CLI11)
