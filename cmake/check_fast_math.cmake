# Checks that every public header refuses -ffast-math and -ffinite-math-only (run by CTest as
# `fast_math_refused`): each header is preprocessed with -ffast-math and must stop with the
# config.hpp #error, which shows it reaches config.hpp; config.hpp alone is then preprocessed with
# -ffinite-math-only, whose refusal every header reaching config.hpp shares (half the compiler
# runs of checking both flags on every header). Arguments: -DCXX=<compiler> -DROOT=<repo>
# -DEIGEN=<Eigen include dirs>.
cmake_minimum_required(VERSION 3.23)
set(base "${ROOT}/include/forcesense")
file(GLOB_RECURSE headers RELATIVE "${ROOT}/include" "${base}/*.hpp")
set(includes -I "${ROOT}/include")
foreach(dir IN LISTS EIGEN)
  list(APPEND includes -isystem "${dir}")
endforeach()
set(failed "")
foreach(flag -ffast-math -ffinite-math-only)
  set(probe_headers "${headers}")
  if(flag STREQUAL "-ffinite-math-only")
    set(probe_headers forcesense/config.hpp)
  endif()
  foreach(h IN LISTS probe_headers)
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/fast_math_probe.cpp" "#include <${h}>\n")
    execute_process(
      COMMAND "${CXX}" -std=c++20 ${flag} ${includes} -E
              "${CMAKE_CURRENT_BINARY_DIR}/fast_math_probe.cpp"
      OUTPUT_QUIET ERROR_VARIABLE err RESULT_VARIABLE rc)
    if(rc EQUAL 0 OR NOT err MATCHES "forcesense must not be built with")
      list(APPEND failed "${h} (${flag})")
    endif()
  endforeach()
endforeach()
list(LENGTH headers n)
if(failed)
  foreach(f IN LISTS failed)
    message(STATUS "not refused: ${f}")
  endforeach()
  message(FATAL_ERROR "fast-math refusal: some of ${n} headers compile under it")
endif()
message(STATUS "fast-math refusal: all ${n} headers refuse -ffast-math and -ffinite-math-only")
