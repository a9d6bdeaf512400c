# Generated C++ for the gRPC API (package motiondb.v1).
file(GLOB PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/v1/*.proto)
if(NOT PROTO_FILES)
  return()
endif()
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
set(GEN_SOURCES)
foreach(proto ${PROTO_FILES})
  get_filename_component(base ${proto} NAME_WE)
  set(out_pb_cc ${GEN_DIR}/motiondb/v1/${base}.pb.cc)
  set(out_grpc_cc ${GEN_DIR}/motiondb/v1/${base}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${out_pb_cc} ${GEN_DIR}/motiondb/v1/${base}.pb.h ${out_grpc_cc} ${GEN_DIR}/motiondb/v1/${base}.grpc.pb.h
    COMMAND ${Protobuf_PROTOC_EXECUTABLE}
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
      --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${proto}
    COMMENT "protoc ${base}.proto")
  list(APPEND GEN_SOURCES ${out_pb_cc} ${out_grpc_cc})
endforeach()

add_library(motiondb_proto STATIC ${GEN_SOURCES})
target_include_directories(motiondb_proto PUBLIC ${GEN_DIR})
target_link_libraries(motiondb_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
target_compile_options(motiondb_proto PRIVATE -w)
