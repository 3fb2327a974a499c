# Every type that crosses a process or a file.
protobuf_generate_cpp(SWARM_PROTO_SRCS SWARM_PROTO_HDRS scenario.proto replay.proto
                      train_config.proto checkpoint.proto)
add_library(swarm_idl STATIC ${SWARM_PROTO_SRCS})
target_include_directories(swarm_idl PUBLIC ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(swarm_idl PUBLIC protobuf::libprotobuf)
# Generated code is not ours to keep warning-free.
target_compile_options(swarm_idl PRIVATE -w)

# The DDS topics: idlc (cyclonedds-tools) writes C, compiled as C into swarm_wire.
idlc_generate(TARGET swarm_wire_idl FILES swarm.idl)
add_library(swarm_wire STATIC ${CMAKE_CURRENT_BINARY_DIR}/swarm.c)
add_dependencies(swarm_wire swarm_wire_idl_generate)
target_include_directories(swarm_wire PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(swarm_wire PUBLIC CycloneDDS::ddsc)
target_compile_options(swarm_wire PRIVATE -w)

# ONNX's own schema (libonnx-dev's onnx.proto, proto2, package onnx) for swarm_export's models:
# compiled with our protoc, never copied into the tree. protobuf_generate_cpp puts a proto
# outside the source tree beside the others, so it is included as "idl/onnx.pb.h".
find_file(SWARM_ONNX_PROTO onnx.proto PATHS /usr/include/onnx NO_DEFAULT_PATH)
if(NOT SWARM_ONNX_PROTO)
  message(FATAL_ERROR "onnx.proto not found in /usr/include/onnx: install libonnx-dev")
endif()
protobuf_generate_cpp(SWARM_ONNX_SRCS SWARM_ONNX_HDRS ${SWARM_ONNX_PROTO})
add_library(swarm_onnx_proto STATIC ${SWARM_ONNX_SRCS})
target_include_directories(swarm_onnx_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(swarm_onnx_proto PUBLIC protobuf::libprotobuf)
target_compile_options(swarm_onnx_proto PRIVATE -w)
