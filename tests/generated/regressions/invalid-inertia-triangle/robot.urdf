<?xml version="1.0"?>
<robot name="generated">
  <link name="base_link"/>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00041666666666666675" ixy="0.0" ixz="0.0" iyy="0.0077083333333333335" iyz="0.0" izz="0.0077083333333333335"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.05"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5" upper="1.5" effort="100.0" velocity="10.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5" upper="1.5" effort="100.0" velocity="10.0"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="forearm"/>
    <child link="end_effector"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
