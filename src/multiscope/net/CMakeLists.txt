# net: the protobuf messages (proto/) and the ZeroMQ plumbing between nodes.
# The library below it does not depend on it; nodes and network clients do.
find_package(Protobuf REQUIRED)
# libzmq by its header and library, not pkg-config: its .pc file's private
# requirements (gssapi, pgm, ...) add include flags that move between the
# first configure and the next, which rebuilt every object that includes
# ZeroMQ on the second `make` (make run after make test).
find_path(MULTISCOPE_ZMQ_INCLUDE_DIR zmq.h REQUIRED)
find_library(MULTISCOPE_ZMQ_LIBRARY zmq REQUIRED)
add_library(multiscope_libzmq INTERFACE)
target_include_directories(multiscope_libzmq SYSTEM INTERFACE ${MULTISCOPE_ZMQ_INCLUDE_DIR})
target_link_libraries(multiscope_libzmq INTERFACE ${MULTISCOPE_ZMQ_LIBRARY})

# protoc from Debian generates the C++ messages into the build tree, under the
# same relative path as in proto/, so sources include "multiscope/v1/messages.pb.h".
set(MULTISCOPE_PROTO_DIR ${PROJECT_SOURCE_DIR}/proto)
set(MULTISCOPE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(MULTISCOPE_PROTO_SRCS)
foreach(proto multiscope/v1/messages.proto)
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  add_custom_command(
    OUTPUT ${MULTISCOPE_PROTO_OUT}/${stem}.pb.cc ${MULTISCOPE_PROTO_OUT}/${stem}.pb.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MULTISCOPE_PROTO_OUT}
    COMMAND protobuf::protoc --cpp_out=${MULTISCOPE_PROTO_OUT} -I ${MULTISCOPE_PROTO_DIR} ${MULTISCOPE_PROTO_DIR}/${proto}
    DEPENDS ${MULTISCOPE_PROTO_DIR}/${proto} protobuf::protoc
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND MULTISCOPE_PROTO_SRCS ${MULTISCOPE_PROTO_OUT}/${stem}.pb.cc)
endforeach()

add_library(multiscope_net
  ${MULTISCOPE_PROTO_SRCS}
  protocol.cpp
  curve_keys.cpp
  zap_handler.cpp
  reply_store.cpp
  request_server.cpp
  request_client.cpp
  telemetry.cpp
)
add_library(multiscope::net ALIAS multiscope_net)
target_include_directories(multiscope_net PUBLIC ${MULTISCOPE_PROTO_OUT})
target_link_libraries(multiscope_net PUBLIC multiscope::common protobuf::libprotobuf multiscope_libzmq)
# Generated code is not ours to keep warning-free.
set_source_files_properties(${MULTISCOPE_PROTO_SRCS} PROPERTIES COMPILE_OPTIONS "-w")
