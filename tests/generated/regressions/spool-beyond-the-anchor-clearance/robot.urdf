<?xml version="1.0"?>
<robot name="generated">
  <link name="world"/>
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.5779320206122991"/>
      <inertia ixx="0.011462145796833132" ixy="0.0" ixz="0.0" iyy="0.012188701051181049" iyz="0.0" izz="0.002026211095928122"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.159 0.093 0.159" rpy="0.0 0.0 -2.0743043354578767"/>
      <mass value="4.434234935577056"/>
      <inertia ixx="0.06786327485086861" ixy="0.0" ixz="0.0" iyy="0.11410194938199548" iyz="0.0" izz="0.09463938195920464"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="-2.7199778475913536 0.0 0.0"/>
  </joint>
  <joint name="revolute1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.5952142084072736 0.8035670762979918 0.0"/>
    <limit lower="0.0" upper="0.5" effort="1.0" velocity="8.790659142410084"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link1"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
