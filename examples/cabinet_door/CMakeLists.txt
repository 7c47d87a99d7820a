# cabinet_door: the thesis' cabinet-door demonstration end to end on the simulated LWA3 and
# cabinet (forcesense_sim): the five steps of forcesense/tasks/door_opening.hpp, the findings
# against the truth, and a Monte Carlo over randomised cabinets. The core is a library
# (cabinet_door_core) so that tests/demo can run single trials. The top-level CMakeLists adds
# this directory when tests or examples are on.
cmake_minimum_required(VERSION 3.23)
project(forcesense_cabinet_door LANGUAGES CXX)
if(NOT TARGET forcesense::forcesense)
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()
if(NOT TARGET forcesense_sim)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../sim ${CMAKE_CURRENT_BINARY_DIR}/sim)
endif()
add_library(cabinet_door_core STATIC demo.cpp fault_trials.cpp)
target_include_directories(cabinet_door_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cabinet_door_core PUBLIC forcesense_sim forcesense::forcesense)
# The demo calls the circle fits: it links them compiled once (forcesense::setup) when the build
# or the installed package has that library, which saves half of demo.cpp's compile time.
if(TARGET forcesense::setup)
  target_link_libraries(cabinet_door_core PUBLIC forcesense::setup)
endif()
if(FORCESENSE_SANITIZE)
  # Hundreds of thousands of IK steps per trial: optimised even in the sanitizer build.
  target_compile_options(cabinet_door_core PRIVATE -O2)
endif()
add_executable(cabinet_door main.cpp)
# JsonWriter and the gnuplot helpers are shared with the RRC demo.
target_include_directories(cabinet_door PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../rrc_collision)
target_link_libraries(cabinet_door PRIVATE cabinet_door_core)
if(COMMAND forcesense_configure_target)
  forcesense_configure_target(cabinet_door_core)
  forcesense_configure_target(cabinet_door)
  add_test(NAME "example: cabinet_door --help" COMMAND cabinet_door --help)
  # Fault mode: exits non-zero unless every injected fault ends in a stop inside its window.
  add_test(NAME "example: cabinet_door --faults" COMMAND cabinet_door --faults --seed 3)
  # The program with --json, twice with the same seed: the same bytes, the promised keys.
  add_test(NAME "example: cabinet_door json"
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cabinet_door> "-DARGS=--seed|3|--json|--trials|4"
                   -DMAX_SECONDS=120 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cabinet_door.cmake)
  # The same with knob latches (--knob, the turn-a-knob policy).
  add_test(NAME "example: cabinet_door --knob json"
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cabinet_door> "-DARGS=--knob|--seed|11|--json|--trials|2"
                   -DMAX_SECONDS=120 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cabinet_door.cmake)
  # --plot: the arc with the hinge fits and the force per step, as PNG files (with gnuplot).
  add_test(NAME "example: cabinet_door --plot"
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:cabinet_door> "-DARGS=--seed|3"
                   -DDIR=${CMAKE_CURRENT_BINARY_DIR}/plot_check
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cabinet_door_plot.cmake)
endif()
if(DEFINED FORCESENSE_BUILD_EXAMPLES AND NOT FORCESENSE_BUILD_EXAMPLES)
  set_target_properties(cabinet_door PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
