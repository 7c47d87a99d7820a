# One Google Benchmark executable per benchmarks/*.cpp, with the KDL twins in the same binary
# when KDL is found. No -march=native: KDL is built for baseline x86-64 (see dependencies.cmake).
file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
set(FORCESENSE_BENCHMARK_TARGETS "")
foreach(source IN LISTS sources)
  get_filename_component(stem "${source}" NAME_WE)
  set(target forcesense_bench_${stem})
  add_executable(${target} ${source})
  forcesense_configure_target(${target})
  target_link_libraries(${target} PRIVATE benchmark::benchmark forcesense_kdl)
  list(APPEND FORCESENSE_BENCHMARK_TARGETS ${target})
endforeach()
set(FORCESENSE_BENCHMARK_TARGETS ${FORCESENSE_BENCHMARK_TARGETS} PARENT_SCOPE)

# The scaling benchmarks' 24- and 48-link synthetic chains (minutes of compile time).
option(FORCESENSE_BENCH_LONG_CHAINS "Also benchmark the 24- and 48-link synthetic chains" OFF)
if(FORCESENSE_BENCH_LONG_CHAINS AND TARGET forcesense_bench_chain)
  target_compile_definitions(forcesense_bench_chain PRIVATE FORCESENSE_BENCH_LONG_CHAINS=1)
endif()

# The Panda generated from its URDF (tests/data/urdf) beside the D-H Panda, when urdf_to_header
# is built.
if(TARGET urdf_to_header AND TARGET forcesense_bench_chain)
  forcesense_add_robot(forcesense_bench_urdf_panda
                       "${PROJECT_SOURCE_DIR}/tests/data/urdf/franka_panda.urdf" panda_link0 panda_link8
                       HEADER urdf_franka_panda.hpp NAME franka_panda_urdf STRUCT FrankaPandaUrdf
                       NAMESPACE forcesense::urdf_bench)
  target_link_libraries(forcesense_bench_chain PRIVATE forcesense_bench_urdf_panda)
  target_compile_definitions(forcesense_bench_chain PRIVATE FORCESENSE_HAVE_URDF_PANDA=1)
endif()
