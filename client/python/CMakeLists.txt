# The Python package `motiondb`, assembled in ${PROJECT_BINARY_DIR}/python/motiondb: the
# hand-written layer (client/python/motiondb/*.py, copied) plus the gRPC stubs generated from
# proto/motiondb/v1/motiondb.proto into motiondb/v1/ (protoc's Python generator and Debian's
# grpc_python_plugin; the generated code imports "motiondb.v1", which is this package).
# Use it with PYTHONPATH=build/python, or install it:
#   cmake --install build --component python [--prefix /usr/local]
# puts it in <prefix>/lib/python3.X/dist-packages (X: Debian's /usr/bin/python3, which searches
# /usr/local/lib/python3.X/dist-packages), or MOTIONDB_PYTHON_INSTALL_DIR.
# Included from proto/CMakeLists.txt (it needs the proto variables), built by default.
set(PY_PKG_ROOT ${PROJECT_BINARY_DIR}/python)
set(PY_PKG_DIR ${PY_PKG_ROOT}/motiondb)
find_program(MOTIONDB_INSTALL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(py_site lib/python3/dist-packages)
if(MOTIONDB_INSTALL_PYTHON)
  execute_process(COMMAND ${MOTIONDB_INSTALL_PYTHON} -c
    "import sys; print('lib/python%d.%d/dist-packages' % sys.version_info[:2])"
    OUTPUT_VARIABLE py_site OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(MOTIONDB_PYTHON_INSTALL_DIR ${py_site} CACHE STRING
  "where `cmake --install --component python` puts the motiondb package (relative to prefix)")

set(proto ${PROJECT_SOURCE_DIR}/proto/motiondb/v1/motiondb.proto)
set(py_outs ${PY_PKG_DIR}/v1/motiondb_pb2.py ${PY_PKG_DIR}/v1/motiondb_pb2_grpc.py)
add_custom_command(
  OUTPUT ${py_outs} ${PY_PKG_DIR}/v1/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PY_PKG_DIR}/v1
  COMMAND ${Protobuf_PROTOC_EXECUTABLE}
    --proto_path=${PROJECT_SOURCE_DIR}/proto
    --python_out=${PY_PKG_ROOT} --grpc_out=${PY_PKG_ROOT}
    --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN}
    ${proto}
  COMMAND ${CMAKE_COMMAND} -E touch ${PY_PKG_DIR}/v1/__init__.py
  DEPENDS ${proto}
  COMMENT "protoc (python) motiondb/v1/motiondb.proto -> python/motiondb/v1")

set(PY_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/__init__.py
  ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/client.py
  ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/errors.py
  ${CMAKE_CURRENT_SOURCE_DIR}/motiondb/types.py)
set(py_copies)
foreach(src ${PY_SOURCES})
  get_filename_component(fname ${src} NAME)
  add_custom_command(
    OUTPUT ${PY_PKG_DIR}/${fname}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${PY_PKG_DIR}/${fname}
    DEPENDS ${src}
    COMMENT "python/motiondb/${fname}")
  list(APPEND py_copies ${PY_PKG_DIR}/${fname})
endforeach()

add_custom_target(motiondb_python ALL DEPENDS ${py_outs} ${py_copies})
set(MOTIONDB_PYTHON_DIR ${PY_PKG_ROOT} CACHE INTERNAL "the assembled Python package's parent")

install(DIRECTORY ${PY_PKG_DIR} DESTINATION ${MOTIONDB_PYTHON_INSTALL_DIR}
  COMPONENT python EXCLUDE_FROM_ALL FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
