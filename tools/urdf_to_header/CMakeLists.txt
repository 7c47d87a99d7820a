# urdf_to_header (see urdf_to_header.cpp) on urdfdom (Debian: liburdfdom-dev). A tool only: no
# forcesense header depends on urdfdom.
add_executable(urdf_to_header urdf_to_header.cpp)
target_compile_features(urdf_to_header PRIVATE cxx_std_20)
target_link_libraries(urdf_to_header PRIVATE Eigen3::Eigen ${urdfdom_LIBRARIES})
target_include_directories(urdf_to_header SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
if(COMMAND forcesense_set_warnings)
  forcesense_set_warnings(urdf_to_header)
endif()
# As a subproject, the tool is built only when forcesense_add_robot() needs it.
if(NOT FORCESENSE_IS_TOP)
  set_target_properties(urdf_to_header PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
