# The learner: losses, updates, buffers, checkpoints, the training loop.
add_library(swarm_learner_lib STATIC config.cpp gae.cpp checkpoint.cpp ppo.cpp ppo_trainer.cpp sac.cpp sac_trainer.cpp trainer.cpp)
target_link_libraries(swarm_learner_lib PUBLIC swarm_common swarm_policy)
