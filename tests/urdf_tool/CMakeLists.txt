# urdf_to_header: every refused input exits 2 with a message naming the problem, and a tiny
# consumer builds against a header generated at build time by forcesense_add_robot().
set(urdf_dir "${CMAKE_CURRENT_SOURCE_DIR}/../data/urdf")
set(out "${CMAKE_CURRENT_BINARY_DIR}/refused.hpp")

function(urdf_tool_refuses name regex)
  add_test(NAME "urdf_tool: ${name}"
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:urdf_to_header> "-DARGS=${ARGN}"
                   "-DEXPECT=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_refusal.cmake)
  set_tests_properties("urdf_tool: ${name}" PROPERTIES LABELS urdf_tool)
endfunction()

urdf_tool_refuses("an invalid URDF exits 2" "is not a valid URDF"
                  "${urdf_dir}/bad_syntax.urdf" world tool0 -o "${out}")
urdf_tool_refuses("a branch between base and tip exits 2" "branches at link 'l3'.*camera_mount"
                  "${urdf_dir}/bad_branch.urdf" world tool0 -o "${out}")
urdf_tool_refuses("a floating joint exits 2" "joint 'j4' is floating"
                  "${urdf_dir}/bad_floating.urdf" world tool0 -o "${out}")
urdf_tool_refuses("a planar joint exits 2" "joint 'j4' is planar"
                  "${urdf_dir}/bad_planar.urdf" world tool0 -o "${out}")
urdf_tool_refuses("a missing tip link exits 2" "no link 'flange' in"
                  "${urdf_dir}/synthetic.urdf" world flange -o "${out}")
urdf_tool_refuses("a missing base link exits 2" "no link 'base' in"
                  "${urdf_dir}/synthetic.urdf" base tool0 -o "${out}")
urdf_tool_refuses("a tip that is not below the base exits 2" "link 'pedestal' is not below link 'l3'"
                  "${urdf_dir}/synthetic.urdf" l3 pedestal -o "${out}")
urdf_tool_refuses("a chain without moving joints exits 2" "no revolute, continuous or prismatic joint"
                  "${urdf_dir}/synthetic.urdf" l5 tool0 -o "${out}")
urdf_tool_refuses("a missing file exits 2" "cannot read"
                  "${urdf_dir}/no_such_file.urdf" world tool0 -o "${out}")
urdf_tool_refuses("a missing output option exits 2" "expected ROBOT.urdf BASE_LINK TIP_LINK and -o HEADER"
                  "${urdf_dir}/synthetic.urdf" world tool0)

# The consumer: a controller of the synthetic arm, its header generated at build time with the
# default namespace and struct name (urdf_robots::SyntheticArm).
forcesense_add_robot(forcesense_urdf_consumer_arm "${urdf_dir}/synthetic.urdf" world tool0 HEADER my_arm.hpp)
add_executable(forcesense_urdf_consumer consumer.cpp)
forcesense_configure_target(forcesense_urdf_consumer)
target_link_libraries(forcesense_urdf_consumer PRIVATE forcesense_urdf_consumer_arm)
add_test(NAME "urdf_tool: a consumer builds and runs on a header from forcesense_add_robot"
         COMMAND forcesense_urdf_consumer)
set_tests_properties("urdf_tool: a consumer builds and runs on a header from forcesense_add_robot"
                     PROPERTIES LABELS urdf_tool)
