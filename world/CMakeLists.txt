# The simulation: Scenario -> World; Step(actions) -> observations, rewards.
add_library(swarm_world STATIC
  batch.cpp geodesic.cpp geometry.cpp islands.cpp metrics.cpp scenario.cpp scripted.cpp sensing.cpp
  tof.cpp world.cpp world_model.cpp world_state.cpp)
target_link_libraries(swarm_world PUBLIC swarm_common PkgConfig::BULLET)
