# The actor: worlds + batched policy inference + trajectory publisher.
add_library(swarm_actor STATIC actor.cpp)
target_link_libraries(swarm_actor PUBLIC swarm_world swarm_policy)
