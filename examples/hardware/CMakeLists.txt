# The hardware layer: thin bindings of real transports (sockets, serial ports, CAN) to the sensor
# policies, as a small library the example programs and tests/hardware link, plus the programs.
# The top-level CMakeLists adds this directory when tests or examples are on (the tests need the
# library even without the examples). It also builds on its own against an installed forcesense.
cmake_minimum_required(VERSION 3.23)
project(forcesense_hardware LANGUAGES CXX)
if(NOT TARGET forcesense::forcesense)
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()
find_package(Threads REQUIRED)

add_library(forcesense_hardware STATIC
  common/udp.cpp common/http.cpp
  netft/rdt.cpp netft/config.cpp netft/client.cpp netft/simulator.cpp
  rrc/telemetry.cpp rrc/recording.cpp)
target_include_directories(forcesense_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(forcesense_hardware PUBLIC cxx_std_20)
target_link_libraries(forcesense_hardware PUBLIC forcesense::forcesense Threads::Threads)
if(COMMAND forcesense_configure_target)
  forcesense_configure_target(forcesense_hardware)
endif()

# Barrett Hand and Schunk LWA3 bus bindings (their own directory, linking forcesense_hardware).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bus/CMakeLists.txt)
  add_subdirectory(bus)
endif()

if(DEFINED FORCESENSE_BUILD_EXAMPLES AND NOT FORCESENSE_BUILD_EXAMPLES)
  return()
endif()

function(forcesense_hardware_program name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE forcesense_hardware)
  if(COMMAND forcesense_configure_target)
    forcesense_configure_target(${name})
  endif()
endfunction()
forcesense_hardware_program(netft_monitor)
forcesense_hardware_program(rrc_monitor)
forcesense_hardware_program(make_rrc_recording)

# rrc_monitor's default input: the simulated recording, generated at build time (deterministic:
# fixed seed), plus a copy with one lost and one malformed line for the fault test.
set(FORCESENSE_RRC_RECORDING ${CMAKE_CURRENT_BINARY_DIR}/rrc_recording.txt)
set(FORCESENSE_RRC_RECORDING_FAULTY ${CMAKE_CURRENT_BINARY_DIR}/rrc_recording_faulty.txt)
add_custom_command(OUTPUT ${FORCESENSE_RRC_RECORDING} ${FORCESENSE_RRC_RECORDING_FAULTY}
  COMMAND make_rrc_recording --out ${FORCESENSE_RRC_RECORDING}
  COMMAND make_rrc_recording --out ${FORCESENSE_RRC_RECORDING_FAULTY} --drop 200 --garble 400
  DEPENDS make_rrc_recording
  COMMENT "Generating the simulated RRC telemetry recordings")
add_custom_target(rrc_recordings ALL DEPENDS ${FORCESENSE_RRC_RECORDING}
                                             ${FORCESENSE_RRC_RECORDING_FAULTY})
add_dependencies(rrc_monitor rrc_recordings)
target_compile_definitions(rrc_monitor PRIVATE
  FORCESENSE_RRC_RECORDING="${FORCESENSE_RRC_RECORDING}")

if(COMMAND forcesense_configure_target)
  # Runs a program (ARGS: "|"-separated) and checks its exit code and output.
  set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_program.cmake)
  function(hardware_test name exe code args)
    add_test(NAME "example: ${exe} ${name}"
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${exe}> "-DARGS=${args}"
                     -DEXPECT_CODE=${code} ${ARGN} -P ${check})
    set_tests_properties("example: ${exe} ${name}" PROPERTIES TIMEOUT 30 LABELS hardware)
  endfunction()

  hardware_test("help" netft_monitor 0 "--help" "-DEXPECT=--address")
  # Nominal runs: a generous time-out, so a loaded CI machine's scheduling stalls are not faults.
  hardware_test("against the loopback simulator" netft_monitor 0 "--timeout|0.5"
                "-DEXPECT=verdict contact" "-DREJECT=sensor_fault [1-9]")
  hardware_test("cycle average" netft_monitor 0 "--average|--timeout|0.5"
                "-DEXPECT=verdict contact" "-DREJECT=sensor_fault [1-9]")
  hardware_test("lbf configuration served from a file" netft_monitor 0
                "--timeout|0.5|--sim-xml|${CMAKE_CURRENT_SOURCE_DIR}/data/netftapi2_us_30_100.xml"
                "-DEXPECT=RDT 1000 Hz.*verdict contact" "-DREJECT=sensor_fault [1-9]")
  hardware_test("configuration from a file" netft_monitor 0
                "--timeout|0.5|--config-xml|${CMAKE_CURRENT_SOURCE_DIR}/data/netftapi2_us_30_100.xml|--sim-xml|${CMAKE_CURRENT_SOURCE_DIR}/data/netftapi2_us_30_100.xml"
                "-DEXPECT=verdict contact" "-DREJECT=sensor_fault [1-9]")
  hardware_test("dropped packet" netft_monitor 3 "--sim-drop|3000"
                "-DEXPECT=sensor_fault.*sequence_gap")
  hardware_test("silent device" netft_monitor 3 "--sim-silent-after|3000"
                "-DEXPECT=sensor_fault.*time_gap")
  hardware_test("status fault" netft_monitor 3 "--sim-status|3000:0x80020000"
                "-DEXPECT=sensor_fault.*device_fault")
  hardware_test("address without value" netft_monitor 2 "--address"
                "-DEXPECT=--address needs a value")
  hardware_test("unknown option" netft_monitor 2 "--speed|3" "-DEXPECT=unknown option '--speed'")

  hardware_test("help" rrc_monitor 0 "--help" "-DEXPECT=--file")
  hardware_test("on the recording" rrc_monitor 0 ""
                "-DEXPECT=verdict collision" "-DREJECT=sensor_fault [1-9]")
  hardware_test("lost and malformed lines" rrc_monitor 3 "--file|${FORCESENSE_RRC_RECORDING_FAULTY}"
                "-DEXPECT=sequence_gap.*verdict sensor_fault.*line 401: not_a_number \\(field 5\\)")
  hardware_test("missing file" rrc_monitor 1 "--file|${CMAKE_CURRENT_BINARY_DIR}/no_such_file"
                "-DEXPECT=cannot open")
endif()
