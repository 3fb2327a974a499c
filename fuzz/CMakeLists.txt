# Fuzz targets (fuzz/fuzz.h). Every build has TARGET_inputs, which runs a target over the
# files of fuzz/corpus/TARGET: the seed corpus and the inputs of every finding, replayed by
# ctest (Fuzz.TARGET). With SWARM_FUZZ=ON (clang; ./swarm fuzz) each is also fuzz_TARGET, a
# libFuzzer binary.
set(fuzz_libs_scenario swarm_world)
set(fuzz_libs_config swarm_config swarm_policy)
set(fuzz_libs_checkpoint swarm_learner_lib)
set(fuzz_libs_replay swarm_tools)
set(fuzz_libs_trajectory swarm_learner_lib)
set(fuzz_libs_weights swarm_policy)
# Seeds beside fuzz/corpus/TARGET: the shipped scenarios and configs.
set(fuzz_seeds_scenario ${PROJECT_SOURCE_DIR}/scenarios)
set(fuzz_seeds_config ${PROJECT_SOURCE_DIR}/configs)
foreach(t scenario config checkpoint replay trajectory weights)
  add_executable(${t}_inputs fuzz_${t}.cpp inputs_main.cpp)
  target_link_libraries(${t}_inputs PRIVATE ${fuzz_libs_${t}})
  add_test(NAME Fuzz.${t} COMMAND ${t}_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                                  ${fuzz_seeds_${t}})
  if(SWARM_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${fuzz_libs_${t}})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
