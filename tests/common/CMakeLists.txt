swarm_test(text_proto_test text_proto_test.cpp swarm_common)
add_subdirectory(nn)
