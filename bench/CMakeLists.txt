# Benchmarks (docs/benchmarks.md). Run them with ./swarm bench, or bench/run BUILD_DIR.
add_executable(world_bench world_bench.cpp)
target_link_libraries(world_bench PRIVATE swarm_world PkgConfig::BULLET Eigen3::Eigen)  # bench/machine.h
add_executable(learner_bench learner_bench.cpp)
target_link_libraries(learner_bench PRIVATE swarm_learner_lib)
# learner_bench times the GEMMs inside the real updates: every call of nn::Gemm and
# nn::GemmBias goes to its wrapper (ld --wrap). These are the two functions' mangled names
# (`nm common/libswarm_nn.a`); when a signature changes, learner_bench stops linking
# ("undefined reference") until they are updated here.
set(_gemm_symbol
  _ZN5swarm2nn4GemmERKN5Eigen3RefIKNS1_6MatrixIfLin1ELin1ELi0ELin1ELin1EEELi0ENS1_11OuterStrideILin1EEEEEbSA_bbNS2_IS4_Li0ES7_EE)
set(_gemm_bias_symbol
  _ZN5swarm2nn8GemmBiasERKN5Eigen3RefIKNS1_6MatrixIfLin1ELin1ELi0ELin1ELin1EEELi0ENS1_11OuterStrideILin1EEEEESA_RKNS2_IKNS3_IfLin1ELi1ELi0ELin1ELi1EEELi0ENS1_11InnerStrideILi1EEEEENS2_IS4_Li0ES7_EE)
target_link_options(learner_bench PRIVATE
  "LINKER:--wrap=${_gemm_symbol}" "LINKER:--wrap=${_gemm_bias_symbol}")
target_compile_definitions(learner_bench PRIVATE
  SWARM_GEMM_SYMBOL="${_gemm_symbol}" SWARM_GEMM_BIAS_SYMBOL="${_gemm_bias_symbol}")
add_executable(nn_bench nn_bench.cpp)
target_link_libraries(nn_bench PRIVATE swarm_nn)

# The flags this binary was compiled with, printed at the top of its report.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bench_type)
get_property(_bench_options DIRECTORY PROPERTY COMPILE_OPTIONS)
string(JOIN " " _bench_options_str ${_bench_options})
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bench_type}} ${_bench_options_str}"
       _bench_flags)
target_compile_definitions(world_bench PRIVATE SWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(_bench world_bench nn_bench learner_bench)
  target_compile_definitions(${_bench} PRIVATE
    SWARM_BENCH_FLAGS="${_bench_flags}"
    SWARM_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
    SWARM_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
endforeach()

# DDS on its own, each side a process (bench/dds_bench.sh runs it against ddsperf).
add_executable(dds_bench dds_bench.cpp)
target_link_libraries(dds_bench PRIVATE swarm_dds)
