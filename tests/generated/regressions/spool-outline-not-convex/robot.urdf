<?xml version="1.0"?>
<robot name="generated">
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0222700675779717"/>
      <inertia ixx="0.03761588515043083" ixy="0.0" ixz="0.0" iyy="0.009323368957218215" iyz="0.0" izz="0.028718462054703433"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.20398572335142517"/>
      <inertia ixx="0.0013635916730289869" ixy="0.0" ixz="0.0" iyy="0.002800630500630898" iyz="0.0" izz="0.002348720046214395"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00046462962962962967" ixy="0.0" ixz="0.0" iyy="0.00027316146181019144" iyz="0.0" izz="0.0007344577581064877"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.08323247288621194"/>
      <inertia ixx="5.548831525747463e-06" ixy="0.0" ixz="0.0" iyy="5.548831525747463e-06" iyz="0.0" izz="5.548831525747463e-06"/>
    </inertial>
  </link>
  <link name="end_effector">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.001"/>
      <inertia ixx="1.6666666666666667e-08" ixy="0.0" ixz="0.0" iyy="1.6666666666666667e-08" iyz="0.0" izz="1.6666666666666667e-08"/>
    </inertial>
  </link>
  <joint name="continuous1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="1.0" velocity="63.74866776461627"/>
  </joint>
  <joint name="continuous2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1.0" velocity="63.74866776461627"/>
  </joint>
  <joint name="revolute3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.0" upper="1.0" effort="1.0" velocity="35.99999999999999"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link3"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
