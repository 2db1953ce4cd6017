<?xml version="1.0"?>
<robot name="generated">
  <link name="link2">
    <inertial>
      <origin xyz="-2.810384803790157e-102 0.12347497372496136 0.2955037504982065" rpy="-1.9086785878450225 2.360330314750386 2.515471766775142"/>
      <mass value="3.886448720673336"/>
      <inertia ixx="0.09814314244305711" ixy="0.0" ixz="0.0" iyy="0.05878983843406855" iyz="0.0" izz="0.04815114150740502"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <link name="base_link"/>
  <link name="world"/>
  <link name="link1">
    <inertial>
      <origin xyz="-0.09824698777323612 4.837221622928984e-276 0.04598230016700494" rpy="-6.515340584001408e-34 3.141592653589793 0.18492553107821763"/>
      <mass value="1.05"/>
      <inertia ixx="0.01855670364931779" ixy="0.0" ixz="0.0" iyy="0.026950316364369727" iyz="0.0" izz="0.011248979591220142"/>
    </inertial>
  </link>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.008627 0.2790723086449496 4.562851362087684e-268" rpy="-2.5963725090273057e-153 0.26759254343567607 1.1578764797649823"/>
  </joint>
  <joint name="continuous1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="2.9233110292091263e-15 -1e-05 -0.4" rpy="1.3914135716134703 -1.0721356418898371 1.8939695998985737"/>
    <axis xyz="-0.9999999999999927 -1.2057288333930637e-07 3.135056079391713e-263"/>
    <limit effort="87.99945439360842" velocity="1551.2487319015336"/>
  </joint>
  <joint name="prismatic2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="-0.000428 4.998657994981325e-201 1.3894379059972275e-306" rpy="0.7826248144661401 0.107 -6.103515625e-05"/>
    <axis xyz="0.5410082769475121 -0.8409856057956135 0.007297610490370303"/>
    <limit lower="-0.47737574628214413" upper="-0.050210575688742376" effort="40.0" velocity="20.959038744068774"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link2"/>
    <child link="end_effector"/>
    <origin xyz="0.01 0.04950360707895948 -0.15453468172966325" rpy="-2.605800317881894 -1.5 -0.209"/>
  </joint>
</robot>
