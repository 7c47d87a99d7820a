# forcesense_add_robot(TARGET URDF BASE TIP [HEADER name.hpp] [NAME name] [STRUCT Ident]
#                      [NAMESPACE ns] [GRAVITY "gx,gy,gz"] [SNAP_ANGLES tol])
#
# Generates, at build time, a robot description header from the serial chain BASE -> TIP of a
# URDF with urdf_to_header (tools/urdf_to_header), and makes TARGET an INTERFACE library that
# carries it: a consumer that links TARGET includes <HEADER> (default <TARGET.hpp>) and uses
# forcesense::Chain<NS::Ident>. The header is regenerated when the URDF or the tool changes. A
# failing urdf_to_header (exit status 2: invalid URDF, branch, unsupported joint, missing link)
# fails the build with its message.
function(forcesense_add_robot target urdf base tip)
  cmake_parse_arguments(PARSE_ARGV 4 arg "" "HEADER;NAME;STRUCT;NAMESPACE;GRAVITY;SNAP_ANGLES" "")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "forcesense_add_robot(${target}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT TARGET urdf_to_header)
    message(FATAL_ERROR "forcesense_add_robot(${target}): urdf_to_header is not built "
                        "(install liburdfdom-dev and configure with FORCESENSE_BUILD_URDF_TOOL=ON)")
  endif()
  get_filename_component(urdf "${urdf}" ABSOLUTE)
  if(NOT arg_HEADER)
    set(arg_HEADER "${target}.hpp")
  endif()
  set(dir "${CMAKE_CURRENT_BINARY_DIR}/${target}_robot")
  set(header "${dir}/${arg_HEADER}")
  set(options "")
  foreach(pair IN ITEMS "NAME;--name" "STRUCT;--struct" "NAMESPACE;--namespace"
                        "GRAVITY;--gravity" "SNAP_ANGLES;--snap-angles")
    list(GET pair 0 key)
    list(GET pair 1 flag)
    if(DEFINED arg_${key})
      list(APPEND options ${flag} "${arg_${key}}")
    endif()
  endforeach()
  # The header is replaced only when its text changes (a rebuilt tool that writes the same text
  # recompiles nothing); the stamp records that the generation ran.
  set(stamp "${dir}/${arg_HEADER}.stamp")
  add_custom_command(OUTPUT "${stamp}"
                     BYPRODUCTS "${header}"
                     COMMAND ${CMAKE_COMMAND} -E make_directory "${dir}"
                     COMMAND urdf_to_header "${urdf}" "${base}" "${tip}" -o "${header}.new" ${options}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different "${header}.new" "${header}"
                     COMMAND ${CMAKE_COMMAND} -E touch "${stamp}"
                     DEPENDS urdf_to_header "${urdf}"
                     COMMENT "urdf_to_header: ${arg_HEADER} from ${urdf} (${base} -> ${tip})"
                     VERBATIM)
  add_custom_target(${target}_header DEPENDS "${stamp}")
  add_library(${target} INTERFACE)
  target_include_directories(${target} INTERFACE "${dir}")
  target_link_libraries(${target} INTERFACE forcesense::forcesense)
  add_dependencies(${target} ${target}_header)
  set_target_properties(${target} PROPERTIES FORCESENSE_ROBOT_HEADER "${header}")
endfunction()
