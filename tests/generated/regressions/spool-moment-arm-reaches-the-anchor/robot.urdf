<?xml version="1.0"?>
<robot name="generated">
  <link name="world"/>
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.2159449989013142"/>
      <inertia ixx="0.022714510586963856" ixy="0.0" ixz="0.0" iyy="0.02680437986681372" iyz="0.0" izz="0.04875091038528564"/>
    </inertial>
  </link>
  <link name="bracket1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.9134366486749357"/>
      <inertia ixx="0.035367217177270364" ixy="0.0" ixz="0.0" iyy="0.05080791861264267" iyz="0.0" izz="0.08604757334666806"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 -0.11783070281130259" rpy="0.0 0.0 0.0"/>
      <mass value="4.999999999999999"/>
      <inertia ixx="0.026597987611070115" ixy="0.0" ixz="0.0" iyy="0.02936341335076066" iyz="0.0" izz="0.04736683118295715"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <joint name="bracket1_mount" type="fixed">
    <parent link="base_link"/>
    <child link="bracket1"/>
    <origin xyz="0.0 0.0 0.0" rpy="-2.1672545072682348 0.0 0.0"/>
  </joint>
  <joint name="revolute1" type="revolute">
    <parent link="bracket1"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.1219912695350907 2.4046022653498884 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="1.0" upper="2.00001" effort="14.202711132774498" velocity="8.166414473164824"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link1"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
