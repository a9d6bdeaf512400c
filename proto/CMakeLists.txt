# Generated C++ for the gRPC API (package motiondb.v1) and the standard health protocol
# (grpc.health.v1, for our clients). Every .proto listed below is compiled; import paths
# are relative to it (motiondb/v1/motiondb.proto).
set(PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/v1/motiondb.proto)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
set(GEN_SOURCES)
foreach(proto ${PROTO_FILES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${proto})
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  set(outs ${GEN_DIR}/${stem}.pb.cc ${GEN_DIR}/${stem}.pb.h
           ${GEN_DIR}/${stem}.grpc.pb.cc ${GEN_DIR}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${Protobuf_PROTOC_EXECUTABLE}
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${proto}
    COMMENT "protoc ${rel}")
  list(APPEND GEN_SOURCES ${GEN_DIR}/${stem}.pb.cc ${GEN_DIR}/${stem}.grpc.pb.cc)
endforeach()

# Plus the small hand-written helpers that belong to the API layer (grpc_code_name.cc).
add_library(motiondb_proto STATIC ${GEN_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/grpc_code_name.cc)
target_include_directories(motiondb_proto PUBLIC ${GEN_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(motiondb_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
# Generated code is not ours to warn about.
set_source_files_properties(${GEN_SOURCES} PROPERTIES COMPILE_OPTIONS -w)

# The Python client package (client/python): the hand-written layer plus stubs generated with
# protoc's Python generator and Debian's grpc_python_plugin (protobuf-compiler-grpc), assembled
# in build/python/motiondb. python3-grpc-tools in bookworm is 1.14, whose bundled protoc is too
# old for the python3-protobuf 4.21 runtime, so protoc itself is used.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(GRPC_PYTHON_PLUGIN)
  add_subdirectory(${PROJECT_SOURCE_DIR}/client/python ${PROJECT_BINARY_DIR}/client-python)
endif()
