# Every type that crosses a process or a file.
protobuf_generate_cpp(SWARM_PROTO_SRCS SWARM_PROTO_HDRS scenario.proto replay.proto
                      train_config.proto checkpoint.proto)
add_library(swarm_idl STATIC ${SWARM_PROTO_SRCS})
target_include_directories(swarm_idl PUBLIC ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(swarm_idl PUBLIC protobuf::libprotobuf)
# Generated code is not ours to keep warning-free.
target_compile_options(swarm_idl PRIVATE -w)
