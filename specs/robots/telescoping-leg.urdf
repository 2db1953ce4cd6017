<?xml version="1.0"?>
<!-- 2-DOF telescoping leg: hip pitch, prismatic shank; chosen numbers (README.md) -->
<!-- Written by specs/robots/build_robots.py; do not edit by hand. -->
<robot name="telescoping_leg">
  <link name="hip_housing"/>
  <link name="thigh">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.009269999999999999" ixy="0" ixz="0" iyy="0.009269999999999999" iyz="0" izz="0.00054"/>
    </inertial>
  </link>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0031850000000000003" ixy="0" ixz="0" iyy="0.0031850000000000003" iyz="0" izz="0.00012"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="hip" type="revolute">
    <parent link="hip_housing"/>
    <child link="thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="40" velocity="8"/>
  </joint>
  <joint name="telescope" type="prismatic">
    <parent link="thigh"/>
    <child link="shank"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.15" effort="200" velocity="1"/>
  </joint>
  <joint name="ankle" type="fixed">
    <parent link="shank"/>
    <child link="end_effector"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
  </joint>
</robot>
