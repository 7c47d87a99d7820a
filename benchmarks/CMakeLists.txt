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
