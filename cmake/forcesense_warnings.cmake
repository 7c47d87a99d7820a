# Warning flags for our own targets only (tests, examples, benchmarks); never on the INTERFACE
# target, so consumers do not inherit them.
option(FORCESENSE_WERROR "Treat warnings as errors in forcesense's own targets" ON)

function(forcesense_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      -Wall -Wextra -Wpedantic -Wconversion -Wshadow
      -Wdouble-promotion -Wold-style-cast -Wundef -Wcast-qual -Wnon-virtual-dtor
      -Woverloaded-virtual -Wimplicit-fallthrough)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      target_compile_options(${target} PRIVATE -Wdocumentation -Wextra-semi)
    endif()
    if(FORCESENSE_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()
