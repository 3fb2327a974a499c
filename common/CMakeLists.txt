# What every process links.
add_library(swarm_common STATIC text_proto.cpp)
target_include_directories(swarm_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(swarm_common PUBLIC swarm_idl protobuf::libprotobuf)
