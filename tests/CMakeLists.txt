# One Catch2 executable per area (tests/<area>/*_test.cpp), every TEST_CASE registered with CTest.
# A new area is a new folder; a new test file is picked up on the next build (CONFIGURE_DEPENDS).
if(Catch2_DIR)
  list(APPEND CMAKE_MODULE_PATH "${Catch2_DIR}")
endif()
include(Catch)

set(FORCESENSE_TEST_SEED 20261212 CACHE STRING "Fixed Catch2 --rng-seed for reproducible property tests")

# Catch2 v3 ships its own main; for v2 we compile one main once and share it.
add_library(forcesense_test_support STATIC support/catch_main.cpp)
target_include_directories(forcesense_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET Catch2::Catch2WithMain)
  target_link_libraries(forcesense_test_support PUBLIC Catch2::Catch2WithMain)
else()
  target_link_libraries(forcesense_test_support PUBLIC Catch2::Catch2)
endif()
target_link_libraries(forcesense_test_support PUBLIC forcesense::forcesense)
forcesense_set_sanitizers(forcesense_test_support)

# Unity build of the test areas: each area's files are compiled in batches of 8 (CMake's
# UNITY_BUILD), which parses the shared headers once per batch instead of once per file: with GCC
# -O3, 27 % less compile time for those areas. On by default, so the plain build, the presets and
# CI compile the tests alike; -DFORCESENSE_UNITY_TESTS=OFF compiles each file on its own (which
# also shows that each file includes what it uses). Test files therefore keep file-local names
# unique within their area and take shared helpers from support/. Files with per-source compile
# options (the -O1 files below) are compiled on their own by CMake. The demo and hardware areas
# stay per file: their files define the same fixtures (`result()`, `Mode`) for different demos and
# devices.
option(FORCESENSE_UNITY_TESTS "Compile each test area's files in batches (unity build)" ON)
set(forcesense_unity_excluded_areas demo hardware)

function(forcesense_add_test_area area)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp")
  if(NOT sources)
    return()
  endif()
  set(target forcesense_${area}_tests)
  add_executable(${target} ${sources} ${ARGN})
  forcesense_configure_target(${target})
  if(FORCESENSE_UNITY_TESTS AND NOT area IN_LIST forcesense_unity_excluded_areas)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  endif()
  target_link_libraries(${target} PRIVATE forcesense_test_support forcesense_kdl)
  catch_discover_tests(${target} TEST_PREFIX "${area}: " EXTRA_ARGS --rng-seed ${FORCESENSE_TEST_SEED}
                       PROPERTIES LABELS ${area})
endfunction()

file(GLOB children RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(area IN LISTS children)
  if(IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${area}"
     AND NOT area MATCHES "^(support|headers|realtime|cmake_consumer|include_check|data|urdf_tool)$")
    forcesense_add_test_area(${area})
  endif()
endforeach()

# The Monte Carlo, 10^8-sample, property and search tests spend minutes inside Eigen at -O0;
# the sanitized build compiles their files (and the shared fits they call) at -O1, sanitizers on.
if(FORCESENSE_SANITIZE)
  set_source_files_properties(
    world/fitting_montecarlo_test.cpp world/fitting_test.cpp sensors/calibration_test.cpp
    safety/observer_test.cpp safety/sensitivity_test.cpp isolation/payload_montecarlo_test.cpp
    isolation/collision_test.cpp isolation/friction_fit_test.cpp
    signal/filters_drift_test.cpp signal/filters_exact_test.cpp
    sim/cabinet_test.cpp realtime/collision_realtime_test.cpp reliability/per_cycle_property_test.cpp
    PROPERTIES COMPILE_OPTIONS -O1)
endif()

# The serial and CAN bindings (examples/hardware/bus, added with examples/hardware by the
# top-level CMakeLists.txt even when the examples are off).
if(TARGET forcesense_hardware_tests AND TARGET forcesense_hardware_bus)
  # util: openpty, for the fake Barrett hand on a pseudo-terminal.
  target_link_libraries(forcesense_hardware_tests PRIVATE forcesense_hardware_bus util)
endif()

# The simulation's tests link it; the main demo's tests link its core library.
if(TARGET forcesense_sim_tests AND TARGET forcesense_sim)
  target_link_libraries(forcesense_sim_tests PRIVATE forcesense_sim)
endif()
if(TARGET forcesense_demo_tests AND TARGET rrc_collision_core)
  target_link_libraries(forcesense_demo_tests PRIVATE rrc_collision_core)
endif()
# The cabinet-door task's tests drive it on the simulated cabinet (the real-time test too, below);
# the demo tests run its trials.
if(TARGET forcesense_tasks_tests AND TARGET forcesense_sim)
  target_link_libraries(forcesense_tasks_tests PRIVATE forcesense_sim)
endif()
if(TARGET forcesense_demo_tests AND TARGET cabinet_door_core)
  target_link_libraries(forcesense_demo_tests PRIVATE cabinet_door_core)
endif()

# The fits' and calibration's own tests link the compiled setup library (forcesense::setup: one
# copy of the fits instead of one per unity batch), so they test the library mode, as does the
# cabinet-door demo; the tasks, sim and real-time tests and the fuzzers compile the same templates
# header-only. Not in the real-time binary: its Eigen is compiled with EIGEN_RUNTIME_NO_MALLOC,
# the library's not.
foreach(area IN ITEMS world sensors)
  if(TARGET forcesense_${area}_tests)
    target_link_libraries(forcesense_${area}_tests PRIVATE forcesense::setup)
  endif()
endforeach()

# The hardware layer's tests link its library, and count allocations in its receive paths.
if(TARGET forcesense_hardware AND TARGET forcesense_hardware_tests)
  target_sources(forcesense_hardware_tests PRIVATE support/alloc_counter.cpp)
  target_link_libraries(forcesense_hardware_tests PRIVATE forcesense_hardware)
endif()

# Real-time rules: counts every heap allocation (malloc family and operator new) across cycles of
# every per-cycle API, with Eigen's own malloc guard on as well.
forcesense_add_test_area(realtime support/alloc_counter.cpp)
if(TARGET forcesense_realtime_tests)
  target_compile_definitions(forcesense_realtime_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  if(TARGET forcesense_sim)
    target_link_libraries(forcesense_realtime_tests PRIVATE forcesense_sim)
  endif()
endif()

# Robot descriptions generated from the URDF fixtures (tests/data/urdf) by forcesense_add_robot():
# the chain tests compare them with the D-H robots and with KDL built from the URDF directly
# (urdfdom, tests only), the real-time test runs their kernels, the header check compiles them.
set(FORCESENSE_GENERATED_ROBOT_HEADERS "")
if(TARGET urdf_to_header)
  set(urdf_dir "${CMAKE_CURRENT_SOURCE_DIR}/data/urdf")
  forcesense_add_robot(forcesense_test_urdf_panda "${urdf_dir}/franka_panda.urdf" panda_link0 panda_link8
                       HEADER urdf_franka_panda.hpp NAME franka_panda_urdf STRUCT FrankaPandaUrdf
                       NAMESPACE forcesense::urdf_test)
  forcesense_add_robot(forcesense_test_urdf_lwa3 "${urdf_dir}/schunk_lwa3.urdf" base_link lwa_7_link
                       HEADER urdf_schunk_lwa3.hpp NAME schunk_lwa3_urdf STRUCT SchunkLwa3Urdf
                       NAMESPACE forcesense::urdf_test SNAP_ANGLES 1e-5)
  forcesense_add_robot(forcesense_test_urdf_synthetic "${urdf_dir}/synthetic.urdf" world tool0
                       HEADER urdf_synthetic.hpp STRUCT SyntheticArm NAMESPACE forcesense::urdf_test
                       GRAVITY "0.5,-1.0,-9.7")
  set(urdf_robots forcesense_test_urdf_panda forcesense_test_urdf_lwa3 forcesense_test_urdf_synthetic)
  foreach(robot IN LISTS urdf_robots)
    get_target_property(header ${robot} FORCESENSE_ROBOT_HEADER)
    list(APPEND FORCESENSE_GENERATED_ROBOT_HEADERS "${header}")
  endforeach()
  foreach(area IN ITEMS chain realtime)
    if(TARGET forcesense_${area}_tests)
      target_link_libraries(forcesense_${area}_tests PRIVATE ${urdf_robots})
      target_compile_definitions(forcesense_${area}_tests PRIVATE FORCESENSE_HAVE_URDF_ROBOTS=1)
    endif()
  endforeach()
  if(TARGET forcesense_chain_tests)
    target_link_libraries(forcesense_chain_tests PRIVATE ${urdfdom_LIBRARIES})
    target_include_directories(forcesense_chain_tests SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
    target_compile_definitions(forcesense_chain_tests PRIVATE
                               FORCESENSE_URDF_DIR="${urdf_dir}")
  endif()
  add_subdirectory(urdf_tool)
endif()

# Every header compiled on its own: a maintainers' check, off in the builds users type (one
# translation unit per header, about a seventh of a plain build's compile time); the asan-ubsan
# preset, which CI runs, turns it on.
option(FORCESENSE_HEADER_CHECK "Compile every header on its own with -fno-exceptions" OFF)
if(FORCESENSE_HEADER_CHECK)
  add_subdirectory(headers)
endif()
add_subdirectory(cmake_consumer)

# Dependencies point down (cmake/check_includes.cmake), checked on the tree and, as a self-test,
# on a fixture tree with three known breaches; every public header refuses -ffast-math.
add_test(NAME include_direction
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
add_test(NAME include_direction_self_test
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/include_check/breach
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
set_tests_properties(include_direction_self_test PROPERTIES
                     PASS_REGULAR_EXPRESSION "include direction: 3 breach\\(es\\) in 4 headers")
# A compiler check: the sanitized build leaves it to the plain build.
if(NOT FORCESENSE_SANITIZE)
  get_target_property(forcesense_eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  add_test(NAME fast_math_refused
           COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DROOT=${PROJECT_SOURCE_DIR}
                   "-DEIGEN=${forcesense_eigen_dirs}" -P ${PROJECT_SOURCE_DIR}/cmake/check_fast_math.cmake
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()
