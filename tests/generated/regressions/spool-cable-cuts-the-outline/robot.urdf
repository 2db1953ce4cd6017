<?xml version="1.0"?>
<robot name="generated">
  <link name="world"/>
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="-1e-05 0.20850892580895825 -2.2250738585072014e-308" rpy="-0.5596517823760463 6.49575725578781e-68 1.401298464324817e-45"/>
      <mass value="3.350014686246102"/>
      <inertia ixx="0.04433409920287953" ixy="0.0" ixz="0.0" iyy="0.12701856314951998" iyz="0.0" izz="0.11831641722812557"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.24998405385278438 1e-11 3.169227282702694e-236" rpy="0.0 0.0 0.0"/>
      <mass value="4.1690311388109125"/>
      <inertia ixx="0.07259979816799485" ixy="-2.8619989330685863e-40" ixz="-0.015257844229339585" iyy="0.11101426675464364" iyz="1.8056890192135997e-40" izz="0.05804274013120114"/>
    </inertial>
  </link>
  <link name="bracket3"/>
  <link name="link3">
    <inertial>
      <origin xyz="1.8872814496623863e-78 0.2117358350563952 0.0" rpy="2.183735887172509 0.0 0.0"/>
      <mass value="3.7929015639211237"/>
      <inertia ixx="0.10527154195230588" ixy="0.0" ixz="0.0" iyy="0.14366526248185954" iyz="0.0" izz="0.0435159409576265"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="-0.2924325813043522 6.103515625e-05 -0.22046913831464104" rpy="2.449000812296254 -2.8958476938711084 -7.693186141898417e-113"/>
  </joint>
  <joint name="revolute1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="-0.0 -4.6268070813369996e-215 5.960464477539063e-08" rpy="-0.11205817547226982 -3.1415926535897927 -2.9866299418539044"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="0.17039068020285691" upper="0.670390680202857" effort="1.0" velocity="10.721150986689183"/>
  </joint>
  <joint name="revolute2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="-2.6778043134075312e-244 0.13034765025489192 4.567214822667847e-70" rpy="-3.141592653589793 1.2296043155707462e-24 2.0133034986333653"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-0.49139185438111577" upper="2.4985849938025453" effort="458.24069782934833" velocity="19.97480003578743"/>
  </joint>
  <joint name="bracket3_mount" type="fixed">
    <parent link="link2"/>
    <child link="bracket3"/>
    <origin xyz="5.440578179478533e-253 0.24847254061608376 0.1369889121866948" rpy="1.2360468867617298 -2.2850007284703437 -2.1424293498803064"/>
  </joint>
  <joint name="continuous3" type="continuous">
    <parent link="bracket3"/>
    <child link="link3"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="1.0" velocity="38.939672884267544"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link3"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
