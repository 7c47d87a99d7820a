cmake_minimum_required(VERSION 3.23) # FILE_SET HEADERS
project(forcesense VERSION 0.1.0 DESCRIPTION "Force and torque data for position-controlled arms"
        LANGUAGES CXX)

string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" FORCESENSE_IS_TOP)
option(FORCESENSE_INSTALL "Generate install rules" ${FORCESENSE_IS_TOP})
option(FORCESENSE_BUILD_TESTS "Build the tests" ${FORCESENSE_IS_TOP})
option(FORCESENSE_BUILD_BENCHMARKS "Build the benchmarks" ${FORCESENSE_IS_TOP})
option(FORCESENSE_BUILD_EXAMPLES "Build the examples" ${FORCESENSE_IS_TOP})
# libFuzzer targets (fuzz/): Clang only, in a build directory of their own (tools/fuzz.sh).
option(FORCESENSE_BUILD_FUZZERS "Build the libFuzzer targets (Clang, own build directory)" OFF)
if(FORCESENSE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FORCESENSE_BUILD_FUZZERS needs Clang (libFuzzer, -fsanitize=fuzzer); "
                        "CMAKE_CXX_COMPILER is ${CMAKE_CXX_COMPILER_ID}. Configure a separate build "
                        "directory with -DCMAKE_CXX_COMPILER=clang++, or run tools/fuzz.sh")
  endif()
  if(FORCESENSE_BUILD_TESTS OR FORCESENSE_BUILD_BENCHMARKS OR FORCESENSE_BUILD_EXAMPLES)
    message(FATAL_ERROR "FORCESENSE_BUILD_FUZZERS instruments the hardware layer for libFuzzer: "
                        "configure it in a build directory of its own with "
                        "-DFORCESENSE_BUILD_TESTS=OFF -DFORCESENSE_BUILD_BENCHMARKS=OFF "
                        "-DFORCESENSE_BUILD_EXAMPLES=OFF (the `fuzz` preset, tools/fuzz.sh)")
  endif()
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

file(GLOB_RECURSE FORCESENSE_HEADERS CONFIGURE_DEPENDS
     RELATIVE "${PROJECT_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}/include/forcesense/*.hpp")

add_library(forcesense INTERFACE)
add_library(forcesense::forcesense ALIAS forcesense)
target_compile_features(forcesense INTERFACE cxx_std_20)
target_link_libraries(forcesense INTERFACE Eigen3::Eigen)
target_sources(forcesense INTERFACE FILE_SET HEADERS BASE_DIRS include FILES ${FORCESENSE_HEADERS})

# Setup code (fits, calibration) is header-only by default. forcesense::setup compiles it once
# (src/*.cpp) for projects that call it from many translation units: linking it defines
# FORCESENSE_COMPILED_SETUP for them, so the headers declare its instantiations extern
# (include/forcesense/config.hpp). Outside our own tree it is built only when something links it.
option(FORCESENSE_BUILD_SETUP_LIBRARY "Build forcesense::setup, the setup code compiled once" ON)
file(GLOB FORCESENSE_SETUP_SOURCES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/*.cpp")
if(FORCESENSE_BUILD_SETUP_LIBRARY AND FORCESENSE_SETUP_SOURCES)
  if(FORCESENSE_IS_TOP)
    add_library(forcesense_setup ${FORCESENSE_SETUP_SOURCES})
  else()
    add_library(forcesense_setup EXCLUDE_FROM_ALL ${FORCESENSE_SETUP_SOURCES})
  endif()
  add_library(forcesense::setup ALIAS forcesense_setup)
  set_target_properties(forcesense_setup PROPERTIES EXPORT_NAME setup POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(forcesense_setup PUBLIC forcesense)
  target_compile_definitions(forcesense_setup PRIVATE FORCESENSE_BUILDING_SETUP
                             INTERFACE FORCESENSE_COMPILED_SETUP)
endif()

if(FORCESENSE_INSTALL)
  include(CMakePackageConfigHelpers)
  set(FORCESENSE_CONFIG_DIR ${CMAKE_INSTALL_DATADIR}/cmake/forcesense)
  install(TARGETS forcesense EXPORT forcesenseTargets FILE_SET HEADERS)
  if(TARGET forcesense_setup)
    install(TARGETS forcesense_setup EXPORT forcesenseTargets)
  endif()
  install(EXPORT forcesenseTargets NAMESPACE forcesense:: DESTINATION ${FORCESENSE_CONFIG_DIR})
  configure_package_config_file(cmake/forcesenseConfig.cmake.in
    ${PROJECT_BINARY_DIR}/forcesenseConfig.cmake INSTALL_DESTINATION ${FORCESENSE_CONFIG_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/forcesenseConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/forcesenseConfig.cmake
                ${PROJECT_BINARY_DIR}/forcesenseConfigVersion.cmake
          DESTINATION ${FORCESENSE_CONFIG_DIR})
  install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/forcesense)
endif()

if(FORCESENSE_BUILD_TESTS OR FORCESENSE_BUILD_BENCHMARKS OR FORCESENSE_BUILD_EXAMPLES OR
   FORCESENSE_BUILD_FUZZERS)
  include(cmake/forcesense_warnings.cmake)
  include(cmake/sanitizers.cmake)
  include(cmake/dependencies.cmake)
  if(TARGET forcesense_setup)
    forcesense_set_warnings(forcesense_setup)
    forcesense_set_sanitizers(forcesense_setup)
    # Sanitized, the tests' Monte Carlo fits would spend minutes at -O0 (tests/CMakeLists.txt).
    if(FORCESENSE_SANITIZE)
      set_source_files_properties(${FORCESENSE_SETUP_SOURCES} PROPERTIES COMPILE_OPTIONS -O1)
    endif()
  endif()
endif()

# tools/urdf_to_header and forcesense_add_robot(): URDF serial chains as robot description
# headers. Built when urdfdom (Debian: liburdfdom-dev) is found; the headers never need it.
find_package(urdfdom QUIET)
option(FORCESENSE_BUILD_URDF_TOOL "Build urdf_to_header (needs urdfdom)" ${urdfdom_FOUND})
if(FORCESENSE_BUILD_URDF_TOOL)
  if(NOT urdfdom_FOUND)
    message(FATAL_ERROR "FORCESENSE_BUILD_URDF_TOOL is ON but urdfdom was not found "
                        "(Debian: apt-get install liburdfdom-dev, or run tools/setup.sh)")
  endif()
  add_subdirectory(tools/urdf_to_header)
  include(cmake/forcesense_add_robot.cmake)
  message(STATUS "forcesense: urdfdom found; urdf_to_header and forcesense_add_robot() on")
else()
  message(STATUS "forcesense: urdfdom not found; urdf_to_header and its tests are skipped")
endif()

if(FORCESENSE_BUILD_TESTS)
  enable_testing()
endif()
# The hardware layer's library (examples/hardware): the examples link it and tests/hardware tests
# it, so it is built when either is on; its programs only with the examples.
if(FORCESENSE_BUILD_TESTS OR FORCESENSE_BUILD_EXAMPLES)
  add_subdirectory(examples/hardware)
  # The simulation and the main demo's core library: tests/sim and tests/demo link them.
  add_subdirectory(examples/sim)
  if(EXISTS ${PROJECT_SOURCE_DIR}/examples/rrc_collision/CMakeLists.txt)
    add_subdirectory(examples/rrc_collision)
  endif()
  if(EXISTS ${PROJECT_SOURCE_DIR}/examples/cabinet_door/CMakeLists.txt)
    add_subdirectory(examples/cabinet_door)
  endif()
endif()
if(FORCESENSE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(FORCESENSE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(FORCESENSE_BUILD_FUZZERS)
  add_subdirectory(examples/hardware)
  add_subdirectory(fuzz)
endif()
if(FORCESENSE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
