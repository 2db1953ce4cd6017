<?xml version="1.0"?>
<!-- 2-DOF planar leg: MIT Mini Cheetah hip and knee pitch, fixed hip (README.md) -->
<!-- Written by specs/robots/build_robots.py; do not edit by hand. -->
<robot name="mini_cheetah_leg">
  <link name="hip_housing"/>
  <link name="thigh">
    <inertial>
      <origin xyz="0 0.016 -0.02" rpy="0 0 0"/>
      <mass value="0.634"/>
      <inertia ixx="0.0020795697319223013" ixy="0.000245" ixz="1.3e-05" iyy="0.0021995697319223016" iyz="1.5e-06" izz="0.0005045697319223015"/>
    </inertial>
  </link>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.064"/>
      <inertia ixx="0.000245" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="6e-06"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="hip" type="revolute">
    <parent link="hip_housing"/>
    <child link="thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="18" velocity="40"/>
  </joint>
  <joint name="knee" type="revolute">
    <parent link="thigh"/>
    <child link="shank"/>
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2" upper="2.8" effort="27.990000000000002" velocity="40"/>
  </joint>
  <joint name="foot" type="fixed">
    <parent link="shank"/>
    <child link="end_effector"/>
    <origin xyz="0 0 -0.175" rpy="0 0 0"/>
  </joint>
</robot>
