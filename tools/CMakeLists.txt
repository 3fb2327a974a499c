# The viewer's page template goes into the library as a string (tools/viewer.h).
file(READ viewer.html VIEWER_HTML)
configure_file(viewer_page.cpp.in viewer_page.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS viewer.html)
# What the tools share: the controllers that fly a world (scripted, a checkpoint's policy)
# and replays (recording, drawing, the 3D viewer).
add_library(swarm_tools STATIC controller.cpp replay.cpp viewer.cpp
                               ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
target_link_libraries(swarm_tools PUBLIC swarm_world swarm_learner_lib)
add_executable(swarm_sim swarm_sim.cpp)
target_link_libraries(swarm_sim PRIVATE swarm_tools)
add_executable(swarm_eval swarm_eval.cpp)
target_link_libraries(swarm_eval PRIVATE swarm_tools Threads::Threads)
# The default suite: scenarios/ of the working directory, else of this source tree.
target_compile_definitions(swarm_eval PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(swarm_replay swarm_replay.cpp)
target_link_libraries(swarm_replay PRIVATE swarm_tools)
add_executable(swarm_learner swarm_learner.cpp)
target_link_libraries(swarm_learner PRIVATE swarm_learner_lib swarm_actor_lib swarm_dds)
add_executable(swarm_actor swarm_actor.cpp)
target_link_libraries(swarm_actor PRIVATE swarm_actor_lib swarm_config swarm_dds)
add_executable(swarm_checkpoint swarm_checkpoint.cpp)
target_link_libraries(swarm_checkpoint PRIVATE swarm_learner_lib)
# The two long-lived DDS processes run on jemalloc: on glibc's malloc the learner's RSS grew
# 0.35-2.7 MiB per 10 minutes in the hour-long soak (0.62 for one living the hour), with
# fragmentation (docs/reliability.md, "Soak"). common/allocator.h says which malloc a
# process has.
if(TARGET PkgConfig::JEMALLOC)
  target_link_libraries(swarm_learner PRIVATE PkgConfig::JEMALLOC)
  target_link_libraries(swarm_actor PRIVATE PkgConfig::JEMALLOC)
endif()
# ONNX export of a checkpoint's deterministic policy (docs/export.md).
add_library(swarm_onnx_export STATIC onnx_export.cpp)
target_link_libraries(swarm_onnx_export PUBLIC swarm_tools swarm_onnx_proto)
add_executable(swarm_export swarm_export.cpp)
target_link_libraries(swarm_export PRIVATE swarm_onnx_export)
