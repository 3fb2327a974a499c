# What every process links.
add_library(swarm_common STATIC allocator.cpp atomic_file.cpp in_process_channel.cpp log.cpp
                                text_proto.cpp)
target_include_directories(swarm_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(swarm_common PUBLIC swarm_idl protobuf::libprotobuf spdlog::spdlog
                                          Threads::Threads)

# Networks and optimisers (common/nn): dense, MLP, LSTM, Gaussian heads, Adam.
add_library(swarm_nn STATIC nn/adam.cpp nn/dense.cpp nn/gaussian.cpp nn/gemm.cpp nn/init.cpp
                            nn/lstm.cpp nn/mlp.cpp nn/parameters.cpp nn/schedule.cpp)
target_link_libraries(swarm_nn PUBLIC swarm_common Eigen3::Eigen)
# GCC 12 warns falsely inside Eigen's AVX-512 intrinsics (maybe-uninitialized).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(swarm_nn PUBLIC -Wno-maybe-uninitialized)
endif()

# The Gaussian policy as actors and the learner run it.
add_library(swarm_policy STATIC policy.cpp)
target_link_libraries(swarm_policy PUBLIC swarm_nn)

# Cyclone DDS: RAII over the C API, QoS, the loopback default, the two DDS channel ends.
add_library(swarm_dds STATIC dds/dds.cpp dds/channel.cpp)
target_link_libraries(swarm_dds PUBLIC swarm_policy swarm_wire CycloneDDS::ddsc Threads::Threads)
