cmake_minimum_required(VERSION 3.23)
project(forcesense_chain_inspect LANGUAGES CXX)
if(NOT TARGET forcesense::forcesense)
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()
add_executable(chain_inspect main.cpp)
target_link_libraries(chain_inspect PRIVATE forcesense::forcesense)
if(COMMAND forcesense_configure_target)
  forcesense_configure_target(chain_inspect)
  # The README's main demo runs these arguments.
  set_property(DIRECTORY PROPERTY FORCESENSE_DEMO_ARGS --robot rrc_k1207i --q-deg -90,90,0,-90,0,-90,0)

  set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_chain_inspect.cmake)
  # Runs chain_inspect with ARGS ("|" separates arguments) through check_chain_inspect.cmake.
  function(chain_inspect_test name mode args)
    add_test(NAME "example: chain_inspect ${name}"
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:chain_inspect> -DMODE=${mode}
                     "-DARGS=${args}" ${ARGN} -P ${check})
  endfunction()

  add_test(NAME "example: chain_inspect" COMMAND chain_inspect --robot rrc_k1207i
                                                 --q-deg -90,90,0,-90,0,-90,0)
  add_test(NAME "example: chain_inspect schunk_lwa3 with gravity"
           COMMAND chain_inspect --robot schunk_lwa3 --q-deg 0,45,0,-30,0,60,0
                   --gravity 0,-6.934,-6.934)
  chain_inspect_test("json" json "--robot|rrc_k1207i|--q-deg|-90,90,0,-90,0,-90,0|--json")
  chain_inspect_test("franka_panda json" json "--robot|franka_panda|--q-deg|0,-45,0,-135,0,90,45|--json")
  chain_inspect_test("wrong count" error "--robot|rrc_k1207i|--q-deg|0,0,0" "-DEXPECT=expected 7 values, got 3")
  chain_inspect_test("not a number" error "--robot|rrc_k1207i|--q-deg|0,0,x,0,0,0,0" "-DEXPECT='x' is not a number")
  chain_inspect_test("empty field" error "--robot|rrc_k1207i|--q-deg|0,,0,0,0,0,0" "-DEXPECT='' is not a number")
  chain_inspect_test("trailing junk" error "--robot|rrc_k1207i|--q-deg|0,0,0,0,0,0,1.5deg" "-DEXPECT='1.5deg' is not a number")
  chain_inspect_test("NaN" error "--robot|rrc_k1207i|--q-deg|0,0,nan,0,0,0,0" "-DEXPECT=not finite")
  chain_inspect_test("Inf gravity" error "--robot|rrc_k1207i|--q-deg|0,0,0,0,0,0,0|--gravity|0,0,inf" "-DEXPECT=--gravity: 'inf' is not finite")
  chain_inspect_test("gravity count" error "--robot|rrc_k1207i|--q-deg|0,0,0,0,0,0,0|--gravity|0,-9.8" "-DEXPECT=--gravity: expected 3 values, got 2")
  chain_inspect_test("unknown robot" error "--robot|ur5|--q-deg|0,0,0,0,0,0" "-DEXPECT=unknown robot 'ur5'")
  chain_inspect_test("unknown flag" error "--robot|rrc_k1207i|--q-deg|0,0,0,0,0,0,0|--speed|3" "-DEXPECT=unknown option '--speed'")
  chain_inspect_test("missing value" error "--robot|rrc_k1207i|--q-deg" "-DEXPECT=--q-deg needs a value")
  chain_inspect_test("missing q" error "--robot|rrc_k1207i" "-DEXPECT=--robot and --q-deg are required")
endif()
