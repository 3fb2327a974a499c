# common/nn: one test per header, plus the no-allocation checks.
foreach(name adam dense gaussian gemm init lstm mlp parameters schedule no_alloc)
  swarm_test(nn_${name}_test ${name}_test.cpp swarm_nn)
endforeach()
