# rrc_collision: the thesis' collision-detection demonstration end to end on the simulated
# RRC K1207i (the project's main demo). The core is a library (rrc_collision_core) so that
# tests/demo can run smaller scenarios; the program adds the report, JSON, CSV and plots.
# The top-level CMakeLists adds this directory when tests or examples are on.
cmake_minimum_required(VERSION 3.23)
project(forcesense_rrc_collision LANGUAGES CXX)
if(NOT TARGET forcesense::forcesense)
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()
if(NOT TARGET forcesense_sim)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../sim ${CMAKE_CURRENT_BINARY_DIR}/sim)
endif()
add_library(rrc_collision_core STATIC demo.cpp report.cpp)
target_include_directories(rrc_collision_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rrc_collision_core PUBLIC forcesense_sim forcesense::forcesense)
if(FORCESENSE_SANITIZE)
  # The simulation integrates ~10^6 steps of Newton-Euler passes; at -O0 the demo would take
  # many minutes, so the sanitizer build optimises this one library (the sanitizers stay on).
  target_compile_options(rrc_collision_core PRIVATE -O2)
endif()
add_executable(rrc_collision main.cpp)
target_link_libraries(rrc_collision PRIVATE rrc_collision_core)
if(COMMAND forcesense_configure_target)
  forcesense_configure_target(rrc_collision_core)
  forcesense_configure_target(rrc_collision)
  # The README's main demo runs the plain text report.
  set_property(DIRECTORY PROPERTY FORCESENSE_DEMO_ARGS)
  add_test(NAME "example: rrc_collision --help" COMMAND rrc_collision --help)
  # The real program with --json, twice with the same seed: one object, the same bytes, every
  # fault stopped, within the time limit (the full default scenario; --quick under sanitizers).
  if(FORCESENSE_SANITIZE)
    set(rrc_args "--seed|7|--json|--quick")
  else()
    set(rrc_args "--seed|7|--json")
  endif()
  add_test(NAME "example: rrc_collision json"
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:rrc_collision> "-DARGS=${rrc_args}"
                   -DMAX_SECONDS=60 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_rrc_collision.cmake)
endif()
if(DEFINED FORCESENSE_BUILD_EXAMPLES AND NOT FORCESENSE_BUILD_EXAMPLES)
  set_target_properties(rrc_collision PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
