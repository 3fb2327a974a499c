cmake_minimum_required(VERSION 3.22)
project(swarm LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SWARM_NATIVE "Compile with -march=native" ON)
option(SWARM_WERROR "Treat warnings as errors" OFF)
# ./swarm sanitize address|thread builds build-address/ or build-thread/ this way.
set(SWARM_SANITIZE "OFF" CACHE STRING "Sanitizers: OFF, address (ASan with UBSan) or thread (TSan)")
set_property(CACHE SWARM_SANITIZE PROPERTY STRINGS OFF address thread)
option(SWARM_FUZZ "Build the libFuzzer targets of fuzz/ (clang; with ASan and UBSan)" OFF)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)
# Position-independent code everywhere, as the Python module (python/), a shared object, needs
# of the static libraries it links. Without semantic interposition the code stays as the
# executables had it (inlining, hence floating-point contraction): nothing is interposed.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
if(SWARM_NATIVE)
  add_compile_options(-march=native)
endif()
if(SWARM_WERROR)
  add_compile_options(-Werror)
endif()
if(SWARM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWARM_FUZZ needs clang (CC=clang CXX=clang++; ./swarm fuzz does this)")
  endif()
  # Coverage for libFuzzer everywhere; the fuzz_* binaries link its main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SWARM_SANITIZE STREQUAL "address")
  # Undefined behaviour stops the test, as memory errors do.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
elseif(SWARM_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT SWARM_SANITIZE STREQUAL "OFF")
  message(FATAL_ERROR "SWARM_SANITIZE is OFF, address or thread, not '${SWARM_SANITIZE}'")
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(Protobuf REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
# jemalloc for swarm_learner and swarm_actor (tools/CMakeLists.txt), not under a sanitizer,
# which brings its own malloc.
if(SWARM_SANITIZE STREQUAL "OFF" AND NOT SWARM_FUZZ)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(world)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
add_subdirectory(fuzz)
add_subdirectory(bench)
add_subdirectory(python)  # after enable_testing(): it registers its tests
