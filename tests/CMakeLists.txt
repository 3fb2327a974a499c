# Tests mirror the source tree: tests/world/geodesic_test.cpp tests world/geodesic.h.
include(GoogleTest)

# A sanitizer build's processes run several times slower: the script tests scale their time
# limits by SWARM_TIME_SCALE (tests/wait_for.sh), and ctest's by the same.
if(SWARM_SANITIZE STREQUAL "thread")
  set(SWARM_TIME_SCALE 10)
elseif(SWARM_SANITIZE STREQUAL "address")
  set(SWARM_TIME_SCALE 4)
else()
  set(SWARM_TIME_SCALE 1)
endif()
# swarm_time_limit(TEST SECONDS): the test's timeout, scaled, and the scale in its environment.
function(swarm_time_limit test seconds)
  math(EXPR scaled "${seconds} * ${SWARM_TIME_SCALE}")
  set_tests_properties(${test} PROPERTIES TIMEOUT ${scaled}
                                          ENVIRONMENT "SWARM_TIME_SCALE=${SWARM_TIME_SCALE}")
endfunction()

# swarm_test(NAME SOURCE LIBRARIES...)
function(swarm_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SWARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  math(EXPR discovery "60 * ${SWARM_TIME_SCALE}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT ${discovery})
endfunction()

add_subdirectory(common)
add_subdirectory(world)
add_subdirectory(scenarios)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)
add_subdirectory(dds)
add_subdirectory(deploy)
