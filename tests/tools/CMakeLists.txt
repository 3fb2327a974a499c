swarm_test(controller_test controller_test.cpp swarm_tools)
swarm_test(replay_test replay_test.cpp swarm_tools)
swarm_test(swarm_eval_test swarm_eval_test.cpp swarm_tools)
add_dependencies(swarm_eval_test swarm_eval)  # runs the binary on suites of its own
# ./swarm train --restarts with real processes on loopback DDS.
add_test(NAME Train.restarts
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_restarts.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(Train.restarts PROPERTIES RUN_SERIAL TRUE)
swarm_time_limit(Train.restarts 240)
# Exports checkpoints to ONNX and checks them against swarm_sim with Debian's python3-onnx.
swarm_test(onnx_export_test onnx_export_test.cpp swarm_tools)
add_dependencies(onnx_export_test swarm_export swarm_sim)
# The 3D viewer's page in headless Chromium: the screenshot against the replay.
add_test(NAME Viewer.screenshot
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
swarm_time_limit(Viewer.screenshot 180)
