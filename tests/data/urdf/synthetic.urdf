<?xml version="1.0"?>
<!-- A made-up serial chain for the generator's tests: origins with general rpy, unnormalised and
     general axes, a prismatic joint along a general axis, a continuous joint, axes along -y and
     +x, fixed joints before the first moving joint (a link with mass: fixed to the base), between
     moving joints (a link with mass and a rotated inertial: merged) and after the last one (the
     flange), inertial origins with rpy. Values are arbitrary, chosen to exercise every case. -->
<robot name="synthetic_arm">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <origin xyz="0.1 -0.05 0.2" rpy="0.1 -0.2 0.3"/>
    <parent link="world"/>
    <child link="pedestal"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="10.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.15" rpy="0 0 0.7"/>
    <parent link="pedestal"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="1.5" effort="120"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 0.02 0.08" rpy="0.3 0.2 -0.1"/>
      <mass value="3.2"/>
      <inertia ixx="0.021" ixy="0.001" ixz="-0.002" iyy="0.018" iyz="0.0015" izz="0.012"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <origin xyz="0.05 0.02 0.2" rpy="1.2 -0.4 0.25"/>
    <parent link="l1"/>
    <child link="l2"/>
    <axis xyz="0.3 0.5 -0.8"/>
    <limit lower="-1.8" upper="1.8" velocity="1.2" effort="90"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.15 -0.01 0.02" rpy="-0.5 0.1 0.4"/>
      <mass value="2.4"/>
      <inertia ixx="0.004" ixy="-0.0005" ixz="0.0007" iyy="0.03" iyz="0.0002" izz="0.028"/>
    </inertial>
  </link>
  <joint name="l2_bracket" type="fixed">
    <origin xyz="0.3 0.0 0.01" rpy="0 1.5707963267948966 0"/>
    <parent link="l2"/>
    <child link="bracket"/>
  </joint>
  <link name="bracket">
    <inertial>
      <origin xyz="0.02 0.01 -0.03" rpy="0.7 0 -0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.0015" iyz="-0.0002" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <origin xyz="0.0 0.04 0.1" rpy="-0.3 0.6 1.1"/>
    <parent link="bracket"/>
    <child link="l3"/>
    <axis xyz="0.6 -0.64 0.48"/>
    <limit lower="-0.1" upper="0.25" velocity="0.5" effort="300"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.0 0.03 0.12" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.009" ixy="0" ixz="0.0004" iyy="0.0085" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="j4" type="continuous">
    <origin xyz="0.02 -0.01 0.25" rpy="0.2 0.1 -0.9"/>
    <parent link="l3"/>
    <child link="l4"/>
    <axis xyz="0 -1 0"/>
    <limit velocity="3.0" effort="20"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0.05 0.0 0.01" rpy="0.4 -0.3 0.2"/>
      <mass value="0.9"/>
      <inertia ixx="0.0012" ixy="0.0001" ixz="0.0002" iyy="0.002" iyz="-0.0001" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <origin xyz="0.12 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <parent link="l4"/>
    <child link="l5"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" velocity="3.0" effort="10"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.03 0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="l5_sensor" type="fixed">
    <origin xyz="0.06 0.0 0.0" rpy="0 -1.5707963267948966 0"/>
    <parent link="l5"/>
    <child link="sensor"/>
  </joint>
  <link name="sensor">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00015"/>
    </inertial>
  </link>
  <joint name="sensor_tool" type="fixed">
    <origin xyz="0 0.01 0.035" rpy="0 0 0.5"/>
    <parent link="sensor"/>
    <child link="tool0"/>
  </joint>
  <link name="tool0"/>
</robot>
