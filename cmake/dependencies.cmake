# Optional reference and test dependencies. None of these is a dependency of the headers.
if(FORCESENSE_BUILD_TESTS)
  find_package(Catch2 REQUIRED)  # v2.13 (Debian 12) or v3
endif()
if(FORCESENSE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# orocos KDL, the independent reference for kinematics and dynamics. Debian's build targets
# baseline x86-64 with Eigen's default alignment: targets that link it must not change Eigen's
# alignment settings (no -march=native), or freeing an Eigen object inside KDL crashes.
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  find_library(FORCESENSE_KDL_LIBRARY NAMES orocos-kdl HINTS ${orocos_kdl_LIBRARY_DIRS})
endif()
if(FORCESENSE_KDL_LIBRARY)
  add_library(forcesense_kdl INTERFACE)
  target_link_libraries(forcesense_kdl INTERFACE ${FORCESENSE_KDL_LIBRARY})
  target_include_directories(forcesense_kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
  target_compile_definitions(forcesense_kdl INTERFACE FORCESENSE_HAVE_KDL=1)
  message(STATUS "forcesense: orocos KDL found (${FORCESENSE_KDL_LIBRARY}); reference checks on")
else()
  add_library(forcesense_kdl INTERFACE)
  target_compile_definitions(forcesense_kdl INTERFACE FORCESENSE_HAVE_KDL=0)
  message(STATUS "forcesense: orocos KDL not found; KDL reference checks will be skipped")
endif()
