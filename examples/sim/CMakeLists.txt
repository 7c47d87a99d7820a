# forcesense_sim: the simulated worlds the examples and tests/sim share (header-only, namespace
# forcesense::sim): the RRC K1207i's truth model, integrator, controller, sensors, collisions and
# faults. The top-level CMakeLists adds this directory when tests or examples are on (the tests
# need it even without the examples). It also builds on its own against an installed forcesense.
cmake_minimum_required(VERSION 3.23)
project(forcesense_sim LANGUAGES CXX)
if(NOT TARGET forcesense::forcesense)
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()
add_library(forcesense_sim INTERFACE)
target_include_directories(forcesense_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(forcesense_sim INTERFACE cxx_std_20)
target_link_libraries(forcesense_sim INTERFACE forcesense::forcesense)
