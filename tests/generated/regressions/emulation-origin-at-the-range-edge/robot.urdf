<?xml version="1.0"?>
<robot name="generated">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00041666666666666675" ixy="0.0" ixz="0.0" iyy="0.0077083333333333335" iyz="0.0" izz="0.0077083333333333335"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="revolute1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.0" upper="1.0" effort="100.0" velocity="10.0"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link1"/>
    <child link="end_effector"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
