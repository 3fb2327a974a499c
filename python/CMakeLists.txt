# The Python module `swarm` (pybind11 + NumPy): WorldBatch as a vectorised environment, the
# scripted controller and a checkpoint's policy (docs/python.md). It lands in build/python/:
#   PYTHONPATH=build/python /usr/bin/python3 -c 'import swarm'
#
# An extension built with sanitizers cannot be imported by a Python without them, and the
# fuzz build links libFuzzer's main: those builds skip the module and its tests.
if(NOT SWARM_SANITIZE STREQUAL "OFF" OR SWARM_FUZZ)
  message(STATUS "python/: the swarm module is not built under sanitizers or fuzzing")
  return()
endif()

# Debian's interpreter, which sees Debian's numpy and torch (a pyenv or venv `python3` on
# PATH does not); -DSWARM_PYTHON=... picks another.
if(EXISTS /usr/bin/python3)
  set(_swarm_default_python /usr/bin/python3)
else()
  find_program(_swarm_default_python python3 REQUIRED)
endif()
set(SWARM_PYTHON "${_swarm_default_python}" CACHE FILEPATH "The Python the swarm module is for")
# What the module needs of the interpreter, checked here so that a missing package is named
# now rather than in a compiler error or a failing test: its headers to build against, numpy
# at run time (torch is the example's alone: its test names it when it is missing).
foreach(_check "import sys" "import numpy"
        "import os, sysconfig; assert os.path.exists(sysconfig.get_paths()['include'] + '/Python.h')")
  execute_process(COMMAND "${SWARM_PYTHON}" -c "${_check}" RESULT_VARIABLE _rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    set(_what "${SWARM_PYTHON} does not run")
    set(_need "python3")
    if(_check MATCHES "numpy")
      string(REPLACE "import " "" _mod "${_check}")
      set(_what "${SWARM_PYTHON} cannot import ${_mod}")
      set(_need "python3-${_mod}")
    elseif(_check MATCHES "Python.h")
      set(_what "${SWARM_PYTHON} has no headers (Python.h)")
      set(_need "python3-dev")
    endif()
    message(FATAL_ERROR "python/: ${_what}: install ${_need} (./swarm setup), or set "
                        "-DSWARM_PYTHON=PYTHON")
  endif()
endforeach()
# pybind11's FindPythonLibsNew reads PYTHON_EXECUTABLE, FindPython reads Python_EXECUTABLE.
set(PYTHON_EXECUTABLE "${SWARM_PYTHON}" CACHE FILEPATH "" FORCE)
set(Python_EXECUTABLE "${SWARM_PYTHON}" CACHE FILEPATH "" FORCE)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "python/: pybind11 not found (its CMake files): install pybind11-dev "
                      "(./swarm setup)")
endif()

# The static libraries it links are position-independent (CMakeLists.txt).
pybind11_add_module(swarm_python MODULE NO_EXTRAS module.cpp vector_env.cpp controllers.cpp)
set_target_properties(swarm_python PROPERTIES OUTPUT_NAME swarm
                                              LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                                              CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(swarm_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(swarm_python PRIVATE swarm_tools)
# The static libraries' symbols stay inside the module: another extension (torch) that brings
# its own copies of the same libraries never meets ours.
target_link_options(swarm_python PRIVATE "LINKER:--exclude-libs,ALL")

add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
