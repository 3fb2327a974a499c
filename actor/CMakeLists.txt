# The actor: worlds + batched policy inference + trajectory publisher.
add_library(swarm_actor_lib STATIC actor.cpp)
target_link_libraries(swarm_actor_lib PUBLIC swarm_world swarm_policy)
