# Tests mirror the source tree: tests/world/geodesic_test.cpp tests world/geodesic.h.
include(GoogleTest)

# swarm_test(NAME SOURCE LIBRARIES...)
function(swarm_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SWARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(common)
add_subdirectory(world)
add_subdirectory(scenarios)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)
add_subdirectory(dds)
add_subdirectory(deploy)
