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
    # GCC 12 at -O2/-O3 reports -Wrestrict inside libstdc++ for `"literal" + std::string&&`
    # (GCC bug 105329, fixed in GCC 13): a false positive in the standard library's inlined
    # std::string code, which no rewrite of ours can rule out in every translation unit. Off on
    # GCC 12 only; GCC 13 and later keep the check.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE -Wno-restrict)
    endif()
    if(FORCESENSE_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()
