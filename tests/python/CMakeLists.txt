# The Python module's tests (python/, docs/python.md), added by python/CMakeLists.txt: each
# runs SWARM_PYTHON with the built module on its path, against python_reference, the same
# WorldBatch stepped from C++.
add_executable(python_reference reference.cpp)
target_link_libraries(python_reference PRIVATE swarm_tools)

# swarm_python_test(NAME SECONDS COMMAND...)
function(swarm_python_test name seconds)
  add_test(NAME ${name} COMMAND ${SWARM_PYTHON} ${ARGN}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES
    TIMEOUT ${seconds}
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SWARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};SWARM_BINARY_DIR=${PROJECT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endfunction()

swarm_python_test(Python.vector_env 120 -m unittest -v vector_env_test)
swarm_python_test(Python.controllers 180 -m unittest -v controllers_test)
swarm_python_test(Python.errors 60 -m unittest -v errors_test)
# The example end to end on a budget of a few updates (the full run is measured by hand,
# docs/python.md).
swarm_python_test(Python.ppo_example_smoke 120 ${PROJECT_SOURCE_DIR}/examples/ppo_exp1a.py
                  --steps 6000 --eval-seeds 1 --out ${CMAKE_CURRENT_BINARY_DIR}/ppo_smoke)
set_tests_properties(Python.ppo_example_smoke PROPERTIES
  PASS_REGULAR_EXPRESSION "eval seeds 1: mean surround fraction [0-9.]+")
