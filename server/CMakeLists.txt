# motiondbd: thin gRPC adapters over engine + storage.
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
if(NOT SERVER_SOURCES OR NOT TARGET motiondb_proto OR NOT TARGET motiondb_storage)
  return()
endif()
find_package(spdlog REQUIRED)
add_library(motiondb_server STATIC ${SERVER_SOURCES})
target_include_directories(motiondb_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_server PUBLIC motiondb_engine motiondb_storage motiondb_proto
  gRPC::grpc++_reflection spdlog::spdlog)
add_executable(motiondbd ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(motiondbd PRIVATE motiondb_server)
