# The learner: losses, updates, buffers, checkpoints, the training loop.
# The training configuration and its checks, which actors apply to a RunSpec too.
add_library(swarm_config STATIC config.cpp)
target_link_libraries(swarm_config PUBLIC swarm_common)
add_library(swarm_learner_lib STATIC checkpoint.cpp gae.cpp intake.cpp loop.cpp ppo.cpp
                                     ppo_trainer.cpp run_log.cpp sac.cpp sac_trainer.cpp trainer.cpp)
target_link_libraries(swarm_learner_lib PUBLIC swarm_config swarm_policy swarm_world)
