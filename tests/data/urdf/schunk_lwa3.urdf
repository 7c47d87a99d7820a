<?xml version="1.0"?>
<!-- Schunk LWA3, expanded by hand from the xacro macro schunk_lwa(parent="base_link", name="lwa",
     origin identity) of ipa320/schunk_modular_robotics, schunk_description/urdf/lwa/lwa.urdf.xacro
     at commit c7dcf31b34dbe456685a6a3980fb4e4bbb4c1357, with xacro:default_inertial from
     schunk_description/urdf/common.xacro at commit 08471b264d345b5c5f2e8af50c42fc51fc63eaaf
     (0.01 kg, 0.001 kg m^2 at the link origin). Joint origins, axes and limits are copied
     verbatim; visuals, collisions, dynamics, Gazebo and transmission blocks are left out (they do
     not enter the chain). -->
<robot name="schunk_lwa3">
  <link name="base_link"/>
  <joint name="lwa_base_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="lwa_base_link"/>
  </joint>
  <link name="lwa_base_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_1_joint" type="revolute">
    <origin xyz="0 0 -0.250" rpy="0 0 3.1415926"/>
    <parent link="lwa_base_link"/>
    <child link="lwa_1_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="370" velocity="2.0" lower="-3.1415" upper="3.1415"/>
  </joint>
  <link name="lwa_1_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_2_joint" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <parent link="lwa_1_link"/>
    <child link="lwa_2_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="370" velocity="2.0" lower="-1.97" upper="1.97"/>
  </joint>
  <link name="lwa_2_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_3_joint" type="revolute">
    <origin xyz="0 -0.408 0" rpy="-1.5708 0 0"/>
    <parent link="lwa_2_link"/>
    <child link="lwa_3_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="176" velocity="2.0" lower="-3.1415" upper="3.1415"/>
  </joint>
  <link name="lwa_3_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_4_joint" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <parent link="lwa_3_link"/>
    <child link="lwa_4_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="176" velocity="2.0" lower="-1.97" upper="1.97"/>
  </joint>
  <link name="lwa_4_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_5_joint" type="revolute">
    <origin xyz="0 -0.3165 0" rpy="-1.5708 0 0"/>
    <parent link="lwa_4_link"/>
    <child link="lwa_5_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="41.6" velocity="2.0" lower="-3.1415" upper="3.1415"/>
  </joint>
  <link name="lwa_5_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_6_joint" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <parent link="lwa_5_link"/>
    <child link="lwa_6_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="20.1" velocity="2.0" lower="-1.97" upper="1.97"/>
  </joint>
  <link name="lwa_6_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
  <joint name="lwa_7_joint" type="revolute">
    <origin xyz="0 -0.1927 0" rpy="-1.5708 0 0"/>
    <parent link="lwa_6_link"/>
    <child link="lwa_7_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="9.6" velocity="2.0" lower="-3.1415" upper="3.1415"/>
  </joint>
  <link name="lwa_7_link">
    <inertial>
      <mass value="0.01" />
      <origin xyz="0 0 0" />
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.001" iyz="0.0" izz="0.001" />
    </inertial>
  </link>
</robot>
