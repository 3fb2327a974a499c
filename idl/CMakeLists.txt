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
