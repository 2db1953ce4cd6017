<?xml version="1.0"?>
<robot name="generated">
  <link name="base_link"/>
  <link name="arm1">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00041666666666666675" ixy="0.0" ixz="0.0" iyy="0.0077083333333333335" iyz="0.0" izz="0.0077083333333333335"/>
    </inertial>
  </link>
  <link name="arm2">
    <inertial>
      <origin xyz="0.125 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00041666666666666675" ixy="0.0" ixz="0.0" iyy="0.005416666666666667" iyz="0.0" izz="0.005416666666666667"/>
    </inertial>
  </link>
  <link name="quill">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00101" ixy="0.0" ixz="0.0" iyy="0.00101" iyz="0.0" izz="2e-05"/>
    </inertial>
  </link>
  <link name="tool_flange">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="2.416666666666667e-05" ixy="0.0" ixz="0.0" iyy="2.416666666666667e-05" iyz="0.0" izz="4.166666666666668e-05"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="arm1"/>
    <origin xyz="0.0 0.0 0.4" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.0" upper="2.0" effort="50.0" velocity="10.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm1"/>
    <child link="arm2"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.5" upper="2.5" effort="30.0" velocity="10.0"/>
  </joint>
  <joint name="quill" type="prismatic">
    <parent link="arm2"/>
    <child link="quill"/>
    <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit lower="0.0" upper="0.2" effort="200.0" velocity="1.0"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="quill"/>
    <child link="tool_flange"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0" upper="3.0" effort="5.0" velocity="10.0"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="tool_flange"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 -0.05" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
