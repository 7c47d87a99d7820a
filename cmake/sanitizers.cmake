# FORCESENSE_SANITIZE=ON builds our own targets with AddressSanitizer and UBSan, halting on the
# first error. Applied PRIVATE per target, never to the INTERFACE target.
option(FORCESENSE_SANITIZE "Build forcesense's own targets with ASan and UBSan" OFF)

function(forcesense_set_sanitizers target)
  if(FORCESENSE_SANITIZE)
    set(flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_compile_options(${target} PRIVATE ${flags})
    target_link_options(${target} PRIVATE ${flags})
    target_compile_definitions(${target} PRIVATE FORCESENSE_SANITIZED=1)
  endif()
endfunction()

# Our standard settings for an executable of ours.
function(forcesense_configure_target target)
  forcesense_set_warnings(${target})
  forcesense_set_sanitizers(${target})
  target_link_libraries(${target} PRIVATE forcesense::forcesense)
endfunction()
