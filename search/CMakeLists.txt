# motiondb_search: how FindSimilar is answered (docs/search.md): the exact ranking of a small
# library, the candidate index of a large one, its clip store, feature file and paper lists,
# and the filters. Engine and storage only: no gRPC, no proto types.
file(GLOB SEARCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT SEARCH_SOURCES OR NOT TARGET motiondb_storage)
  return()
endif()
add_library(motiondb_search STATIC ${SEARCH_SOURCES})
target_include_directories(motiondb_search PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_search PUBLIC motiondb_engine motiondb_storage Threads::Threads)
