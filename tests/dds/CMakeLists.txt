# Real processes on loopback DDS (and in network namespaces): tests/dds/integration.sh runs
# one case per ctest test, with the learner, actors and the hostile publisher it builds.
add_executable(bad_publisher bad_publisher.cpp)
target_link_libraries(bad_publisher PRIVATE swarm_dds)
swarm_test(dds_channel_test channel_test.cpp swarm_dds)
foreach(case train kill_actor late_actor kill_learner bad_input hostile_weights secure partitions netns)
  add_test(NAME Dds.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration.sh ${case} ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(Dds.${case} PROPERTIES RUN_SERIAL TRUE)
  swarm_time_limit(Dds.${case} 240)
endforeach()
