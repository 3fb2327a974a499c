swarm_test(geodesic_test geodesic_test.cpp swarm_world)
swarm_test(sensing_test sensing_test.cpp swarm_world)
swarm_test(islands_test islands_test.cpp swarm_world)
swarm_test(world_test world_test.cpp swarm_world)
swarm_test(scenario_test scenario_test.cpp swarm_world)
add_dependencies(scenario_test swarm_sim)  # runs the binary on bad files
swarm_test(batch_test batch_test.cpp swarm_world)
swarm_test(world_model_test world_model_test.cpp swarm_world)
swarm_test(world_state_test world_state_test.cpp swarm_world)
