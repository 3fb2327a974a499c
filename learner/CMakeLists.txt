# The learner: losses, updates, buffers, checkpoints, the training loop.
add_library(swarm_learner_lib STATIC checkpoint.cpp config.cpp gae.cpp intake.cpp loop.cpp ppo.cpp
                                     ppo_trainer.cpp run_log.cpp sac.cpp sac_trainer.cpp trainer.cpp)
target_link_libraries(swarm_learner_lib PUBLIC swarm_common swarm_policy)
