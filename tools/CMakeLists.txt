add_executable(swarm_sim swarm_sim.cpp)
target_link_libraries(swarm_sim PRIVATE swarm_world)
add_executable(swarm_replay swarm_replay.cpp)
target_link_libraries(swarm_replay PRIVATE swarm_idl)
