add_executable(swarm_sim swarm_sim.cpp)
target_link_libraries(swarm_sim PRIVATE swarm_world swarm_learner_lib)
add_executable(swarm_replay swarm_replay.cpp)
target_link_libraries(swarm_replay PRIVATE swarm_idl)
# In-process training (learner + actor threads), shared by swarm_learner and the tests.
add_library(swarm_local STATIC local_run.cpp)
target_link_libraries(swarm_local PUBLIC swarm_learner_lib swarm_actor Threads::Threads)
add_executable(swarm_learner swarm_learner.cpp)
target_link_libraries(swarm_learner PRIVATE swarm_local)
