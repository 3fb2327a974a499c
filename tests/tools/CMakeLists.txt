swarm_test(controller_test controller_test.cpp swarm_tools)
swarm_test(swarm_eval_test swarm_eval_test.cpp swarm_tools)
add_dependencies(swarm_eval_test swarm_eval)  # runs the binary on suites of its own
