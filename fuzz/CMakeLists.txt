# libFuzzer targets: one per parser, decoder or setup entry point, and one for the per-cycle
# chain. Built only with FORCESENSE_BUILD_FUZZERS=ON (Clang, a build directory of its own: the
# `fuzz` preset); tools/fuzz.sh builds and runs them. Each target aborts with a message when an
# invariant it checks fails, so libFuzzer saves the input as a crash.
set(FORCESENSE_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all
                          -fno-omit-frame-pointer)

# The hardware layer is instrumented for coverage and the sanitizers as well.
foreach(lib IN ITEMS forcesense_hardware forcesense_hardware_bus)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${FORCESENSE_FUZZ_FLAGS})
endforeach()

set(FORCESENSE_FUZZ_TARGETS "")
function(forcesense_add_fuzzer name)
  set(target forcesense_fuzz_${name})
  add_executable(${target} ${name}_fuzz.cpp)
  forcesense_set_warnings(${target})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer ${FORCESENSE_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer ${FORCESENSE_FUZZ_FLAGS})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                               ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${target} PRIVATE forcesense::forcesense ${ARGN})
  set(FORCESENSE_FUZZ_TARGETS ${FORCESENSE_FUZZ_TARGETS} ${target} PARENT_SCOPE)
endfunction()

forcesense_add_fuzzer(netft_rdt forcesense_hardware)
forcesense_add_fuzzer(netft_xml forcesense_hardware)
forcesense_add_fuzzer(rrc_line forcesense_hardware)
forcesense_add_fuzzer(bh8_reply forcesense_hardware_bus)
forcesense_add_fuzzer(can_frame forcesense_hardware_bus)
forcesense_add_fuzzer(calibration)
forcesense_add_fuzzer(fitting)
forcesense_add_fuzzer(payload)
forcesense_add_fuzzer(cycle)

# `fuzzers`: every target above, nothing else.
add_custom_target(fuzzers DEPENDS ${FORCESENSE_FUZZ_TARGETS})
