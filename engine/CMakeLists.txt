# The pure engine: standard library only (no gRPC, SQLite or logging).
file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(motiondb_engine STATIC ${ENGINE_SOURCES})
target_include_directories(motiondb_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(motiondb_engine PUBLIC MOTIONDB_VERSION="${PROJECT_VERSION}")
