<?xml version="1.0"?>
<!-- 4-axis SCARA: shoulder, elbow, quill (prismatic), tool yaw; chosen numbers (README.md) -->
<!-- Written by specs/robots/build_robots.py; do not edit by hand. -->
<robot name="scara">
  <link name="base_link"/>
  <link name="arm1">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="3.6"/>
      <inertia ixx="0.00288" ixy="0" ixz="0" iyy="0.033127500000000004" iyz="0" izz="0.033127500000000004"/>
    </inertial>
  </link>
  <link name="arm2">
    <inertial>
      <origin xyz="0.1375 0 0" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.0014700000000000002" ixy="0" ixz="0" iyy="0.015860000000000003" iyz="0" izz="0.015860000000000003"/>
    </inertial>
  </link>
  <link name="quill">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00678515625" ixy="0" ixz="0" iyy="0.00678515625" iyz="0" izz="7.031250000000002e-05"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001075" ixy="0" ixz="0" iyy="0.0001075" iyz="0" izz="0.000135"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="arm1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="6"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm1"/>
    <child link="arm2"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="8"/>
  </joint>
  <joint name="quill" type="prismatic">
    <parent link="arm2"/>
    <child link="quill"/>
    <origin xyz="0.275 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.18" effort="150" velocity="1.2"/>
  </joint>
  <joint name="tool_yaw" type="revolute">
    <parent link="quill"/>
    <child link="tool"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="5" velocity="12"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="tool"/>
    <child link="end_effector"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
  </joint>
</robot>
