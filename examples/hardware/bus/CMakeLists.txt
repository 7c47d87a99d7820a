# forcesense_hardware_bus: the serial and CAN bindings (Barrett BH8-262 over a tty, Schunk LWA3
# modules over SocketCAN). Added from examples/hardware/, which the top-level CMakeLists.txt adds
# whenever tests or examples are on; the guard keeps the target single if added twice.
if(TARGET forcesense_hardware_bus)
  return()
endif()
add_library(forcesense_hardware_bus STATIC barrett_bh8.cpp schunk_m5.cpp)
target_include_directories(forcesense_hardware_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(forcesense_hardware_bus PUBLIC cxx_std_20)
target_link_libraries(forcesense_hardware_bus PUBLIC forcesense::forcesense)
if(COMMAND forcesense_configure_target)
  forcesense_configure_target(forcesense_hardware_bus)
endif()
