# trajlut::proto — the wire protocol (messages.proto, described in PROTOCOL.md),
# envelope encode/decode with validation, CellResult conversions, CURVE key files.
find_package(Protobuf REQUIRED)

add_library(trajlut_proto STATIC
  messages.proto
  src/wire.cpp
  src/convert.cpp
  src/curve_keys.cpp)
add_library(trajlut::proto ALIAS trajlut_proto)
# Generated into gen/trajlut/proto/ so users include "trajlut/proto/messages.pb.h".
set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/trajlut/proto)
file(MAKE_DIRECTORY ${_gen_dir})
protobuf_generate(TARGET trajlut_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${_gen_dir})
target_include_directories(trajlut_proto PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
target_link_libraries(trajlut_proto
  PUBLIC protobuf::libprotobuf trajlut::common
  PRIVATE PkgConfig::ZMQ)
set_target_properties(trajlut_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
