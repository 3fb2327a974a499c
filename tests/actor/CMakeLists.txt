swarm_test(actor_test actor_test.cpp swarm_actor_lib)
