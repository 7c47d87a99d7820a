# A tiny user project. FORCESENSE_SOURCE_DIR set: consumes forcesense through add_subdirectory();
# otherwise through find_package() against an installed prefix (CMAKE_PREFIX_PATH). With
# FORCESENSE_CONSUMER_COMPILED it links the compiled setup library instead of the headers alone.
cmake_minimum_required(VERSION 3.23)
project(forcesense_consumer LANGUAGES CXX)

if(FORCESENSE_SOURCE_DIR)
  add_subdirectory(${FORCESENSE_SOURCE_DIR} forcesense)
  foreach(opt FORCESENSE_BUILD_TESTS FORCESENSE_BUILD_BENCHMARKS FORCESENSE_BUILD_EXAMPLES
              FORCESENSE_INSTALL)
    if(${opt})
      message(FATAL_ERROR "${opt} is ON in a subproject; it must default to OFF")
    endif()
  endforeach()
  # The compiled setup library is offered to the parent, and built only when something links it.
  if(NOT TARGET forcesense::setup)
    message(FATAL_ERROR "forcesense::setup is missing in a subproject")
  endif()
  get_target_property(setup_excluded forcesense::setup EXCLUDE_FROM_ALL)
  if(NOT setup_excluded)
    message(FATAL_ERROR "forcesense::setup is built by `all` in a subproject; it must be EXCLUDE_FROM_ALL")
  endif()
else()
  find_package(forcesense 0.1 CONFIG REQUIRED)
endif()

# Consumers never inherit our warning or sanitizer flags.
get_target_property(opts forcesense::forcesense INTERFACE_COMPILE_OPTIONS)
get_target_property(link_opts forcesense::forcesense INTERFACE_LINK_OPTIONS)
if(opts OR link_opts)
  message(FATAL_ERROR "forcesense::forcesense imposes flags on consumers: ${opts} ${link_opts}")
endif()

add_executable(consumer main.cpp)
# FORCESENSE_CONSUMER_COMPILED: the setup code comes compiled from forcesense::setup.
if(FORCESENSE_CONSUMER_COMPILED)
  target_link_libraries(consumer PRIVATE forcesense::setup)
  target_compile_definitions(consumer PRIVATE FORCESENSE_CONSUMER_COMPILED)
else()
  target_link_libraries(consumer PRIVATE forcesense::forcesense)
endif()
enable_testing()
add_test(NAME consumer COMMAND consumer)
