# The actor: worlds + batched policy inference + trajectory publisher; its heartbeat; actor
# threads in the learner's process.
add_library(swarm_actor_lib STATIC actor.cpp heartbeat.cpp local_actors.cpp)
target_link_libraries(swarm_actor_lib PUBLIC swarm_world swarm_policy)
