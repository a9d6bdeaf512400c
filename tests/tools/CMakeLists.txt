# Small programs the tool checks use (tests/tools/*_check.py): fk_dump prints the engine's
# forward kinematics of a BVH file as JSON. Built into build/bin.
add_executable(fk_dump ${CMAKE_CURRENT_SOURCE_DIR}/fk_dump.cc)
target_link_libraries(fk_dump PRIVATE motiondb_engine nlohmann_json::nlohmann_json)
