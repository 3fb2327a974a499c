# Benchmarks (docs/benchmarks.md). Run them with ./swarm bench, or bench/run BUILD_DIR.
add_executable(world_bench world_bench.cpp)
target_link_libraries(world_bench PRIVATE swarm_world PkgConfig::BULLET)
add_executable(learner_bench learner_bench.cpp)
target_link_libraries(learner_bench PRIVATE swarm_learner_lib)
add_executable(nn_bench nn_bench.cpp)
target_link_libraries(nn_bench PRIVATE swarm_nn)

# The flags this binary was compiled with, printed at the top of its report.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bench_type)
get_property(_bench_options DIRECTORY PROPERTY COMPILE_OPTIONS)
string(JOIN " " _bench_options_str ${_bench_options})
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bench_type}} ${_bench_options_str}"
       _bench_flags)
target_compile_definitions(world_bench PRIVATE
  SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SWARM_BENCH_FLAGS="${_bench_flags}"
  SWARM_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  SWARM_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
target_compile_definitions(nn_bench PRIVATE
  SWARM_BENCH_FLAGS="${_bench_flags}"
  SWARM_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  SWARM_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
