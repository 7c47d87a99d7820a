# Install test: install into a temporary prefix, then build and run a consumer against it with
# find_package(); a second consumer pulls the source tree in with add_subdirectory().
# Packaging checks: they compile and link, so a sanitized build adds nothing to them and leaves
# them to the plain build (CI runs both).
if(NOT FORCESENSE_SANITIZE)
  set(prefix "${CMAKE_CURRENT_BINARY_DIR}/prefix")
  set(generator_args --build-generator "${CMAKE_GENERATOR}")
  if(CMAKE_GENERATOR_PLATFORM)
    list(APPEND generator_args --build-generator-platform "${CMAKE_GENERATOR_PLATFORM}")
  endif()

  add_test(NAME "install: into a temporary prefix"
           COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
  set_tests_properties("install: into a temporary prefix" PROPERTIES FIXTURES_SETUP forcesense_installed
                       LABELS install)

  add_test(NAME "install: consumer through find_package"
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                   ${CMAKE_CURRENT_SOURCE_DIR}/project ${CMAKE_CURRENT_BINARY_DIR}/find_package
                   ${generator_args} --build-noclean
                   --build-options -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
  set_tests_properties("install: consumer through find_package" PROPERTIES
                       FIXTURES_REQUIRED forcesense_installed LABELS install)

  add_test(NAME "install: consumer through add_subdirectory"
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                   ${CMAKE_CURRENT_SOURCE_DIR}/project ${CMAKE_CURRENT_BINARY_DIR}/add_subdirectory
                   ${generator_args} --build-noclean
                   --build-options -DFORCESENSE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                                   -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                   --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
  set_tests_properties("install: consumer through add_subdirectory" PROPERTIES LABELS install)

  # The same consumer with the setup code compiled once in forcesense::setup, installed. Vendored,
  # the library is the target this build compiles and its tests link; the add_subdirectory
  # consumer above checks that a parent project sees it, and does not build it unless linked.
  if(TARGET forcesense_setup)
    add_test(NAME "install: consumer of the compiled setup library through find_package"
             COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                     ${CMAKE_CURRENT_SOURCE_DIR}/project ${CMAKE_CURRENT_BINARY_DIR}/find_package_compiled
                     ${generator_args} --build-noclean
                     --build-options -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                                     -DFORCESENSE_CONSUMER_COMPILED=ON
                     --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
    set_tests_properties("install: consumer of the compiled setup library through find_package"
                         PROPERTIES FIXTURES_REQUIRED forcesense_installed LABELS install)
  endif()
  # Each builds a project from scratch (about 20 s): start them first, beside the short tests,
  # instead of leaving them for the end of a parallel run (CTest orders by COST).
  get_directory_property(consumer_tests TESTS)
  set_tests_properties(${consumer_tests} PROPERTIES COST 1000)
endif()

add_test(NAME "docs: the README usage example is examples/quickstart/main.cpp"
         COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
                 -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/quickstart/main.cpp
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_check.cmake)
set_tests_properties("docs: the README usage example is examples/quickstart/main.cpp" PROPERTIES LABELS docs)
