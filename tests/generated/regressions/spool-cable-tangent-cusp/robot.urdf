<?xml version="1.0"?>
<robot name="generated">
  <link name="base_link">
    <inertial>
      <origin xyz="-1.192092896e-07 0.21604778754319026 0.3" rpy="0.0 0.0 0.0"/>
      <mass value="4.735525522028122"/>
      <inertia ixx="0.11903869446303755" ixy="0.0" ixz="0.0" iyy="0.1230979686386962" iyz="0.0" izz="0.0836356428989362"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.08348203584623314" ixy="0.0" ixz="0.0" iyy="0.059333515237794045" iyz="0.0" izz="0.08094902504819927"/>
    </inertial>
  </link>
  <link name="end_effector">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.001"/>
      <inertia ixx="8.676275682141376e-08" ixy="0.0" ixz="0.0" iyy="7.391620673384119e-08" iyz="0.0" izz="7.951321675423924e-08"/>
    </inertial>
  </link>
  <joint name="prismatic1" type="prismatic">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="-2.5895947644397435 1.255719591472511 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.37470469897253494" upper="0.12529530102746506" effort="10.0" velocity="11.2803212611366"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link1"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
