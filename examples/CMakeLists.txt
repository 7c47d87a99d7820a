# Every examples/<name>/ with a CMakeLists.txt. Each also builds on its own against an installed
# forcesense (find_package), so users can copy one out as a starting point.
file(GLOB children RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(child IN LISTS children)
  if((child STREQUAL "hardware" AND TARGET forcesense_hardware)
     OR (child STREQUAL "sim" AND TARGET forcesense_sim)
     OR (child STREQUAL "rrc_collision" AND TARGET rrc_collision)
     OR (child STREQUAL "cabinet_door" AND TARGET cabinet_door))
    continue()  # added from the top-level CMakeLists (their libraries are needed by the tests)
  endif()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt")
    add_subdirectory(${child})
  endif()
endforeach()

# `cmake --workflow --preset demo` builds and runs the main demo: the most useful example there is.
foreach(candidate rrc_collision chain_inspect quickstart)
  if(TARGET ${candidate})
    get_property(demo_args DIRECTORY ${candidate} PROPERTY FORCESENSE_DEMO_ARGS)
    add_custom_target(demo COMMAND ${candidate} ${demo_args} DEPENDS ${candidate} USES_TERMINAL
                      COMMENT "Running the ${candidate} demo")
    break()
  endif()
endforeach()
