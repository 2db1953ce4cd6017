<?xml version="1.0"?>
<robot name="generated">
  <link name="link1">
    <inertial>
      <origin xyz="-0.1911673596497861 0.20163520931330786 1.9977163645483554e-122" rpy="0.15226280416616333 -2.794084410254662 1.5"/>
      <mass value="4.101110582795624"/>
      <inertia ixx="0.08859647115744945" ixy="0.0" ixz="0.0" iyy="0.08959809318822665" iyz="0.0" izz="0.007314956729191792"/>
    </inertial>
  </link>
  <link name="base_link"/>
  <link name="end_effector">
    <inertial>
      <origin xyz="1.1754943508222875e-38 0.29999999999999993 -0.15479892255083302" rpy="1.9126411744391456 3.1034742030277593 2.5441233346782008e-207"/>
      <mass value="0.0036867294533697264"/>
      <inertia ixx="2.0817447100802565e-07" ixy="0.0" ixz="0.0" iyy="1.883065628712165e-07" iyz="0.0" izz="9.279244109478033e-08"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="-0.08396123493839638 -5.921591257608377e-208 0.1857223491058207" rpy="0.0 0.0 0.0"/>
      <mass value="1.3"/>
      <inertia ixx="0.02847469961698076" ixy="-1.0802988728900559e-183" ixz="0.0016022346402314086" iyy="0.048929389632410336" iyz="-3.690682894823128e-184" izz="0.024332182584533107"/>
    </inertial>
  </link>
  <link name="world"/>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.039136073442669894 0.42125362795109367 5.960464477539063e-08" rpy="0.0 1.7514428760885396e-199 5.960464477539063e-08"/>
  </joint>
  <joint name="continuous1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="-8.119861266762447e-32 0.28801844890371897 -0.0005113761005822726" rpy="-2.4220384828162085 -3.1361112345063225 2.1852355055838438e-144"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="81.1703849375676" velocity="797.8827357123132"/>
  </joint>
  <joint name="continuous2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="-0.20986285209529318 0.060149 -0.1397162927394056" rpy="-3.1415926535897927 -0.3837326769204896 -0.4024494436818977"/>
    <axis xyz="1.0 -1.5252858529849065e-241 -3.369062236490727e-72"/>
    <limit effort="2.0" velocity="797.8827357123132"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link2"/>
    <child link="end_effector"/>
    <origin xyz="-0.1634797690315004 0.01478580230041976 3.044963936307439e-173" rpy="-1.5117392362750224 5.960464477539063e-08 2.7218528311499275e-173"/>
  </joint>
</robot>
