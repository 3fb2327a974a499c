swarm_test(text_proto_test text_proto_test.cpp swarm_common)
add_subdirectory(nn)
swarm_test(policy_test policy_test.cpp swarm_policy)
swarm_test(allocator_test allocator_test.cpp swarm_common)
