<?xml version="1.0"?>
<robot name="generated">
  <link name="link4">
    <inertial>
      <origin xyz="0.02417887323924217 -2.6734819804724827e-157 -0.27057871323555316" rpy="1.4354879122545405 -0.37922190742465345 0.1"/>
      <mass value="2.00001"/>
      <inertia ixx="0.0074855090780237415" ixy="0.0" ixz="0.0" iyy="0.029756594978397083" iyz="0.0" izz="0.03419676373264968"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="4.61970655839281e-277 -5.960464477539063e-08 0.0039355066361021485" rpy="-3.7179333888780965e-78 -0.6765135517182732 1.192092896e-07"/>
      <mass value="4.202797422112321"/>
      <inertia ixx="0.0064491660347850725" ixy="0.0" ixz="0.0" iyy="0.005661288647783227" iyz="0.0" izz="0.0010680638818093343"/>
    </inertial>
  </link>
  <link name="bracket2">
    <inertial>
      <origin xyz="1e-12 -1.675226686650693e-299 0.175775240615966" rpy="-1.7459822438084763e-248 2.4053891054953595e-103 0.33750885298436284"/>
      <mass value="2.728092636925503"/>
      <inertia ixx="0.05577332753369218" ixy="0.0" ixz="0.0" iyy="0.019967111674044944" iyz="0.0" izz="0.03694292112503286"/>
    </inertial>
  </link>
  <link name="world"/>
  <link name="base_link"/>
  <link name="link3">
    <inertial>
      <origin xyz="1e-07 -0.3 1e-300" rpy="0.0 0.0 0.0"/>
      <mass value="2.2730723175427956"/>
      <inertia ixx="0.04694584768568787" ixy="0.00023948834261322847" ixz="-0.0018001738621849935" iyy="0.048984303752996866" iyz="-0.015531215906178173" izz="0.021583863908836834"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <link name="link2">
    <inertial>
      <origin xyz="0.20785236535003165 -0.24849042609990615 -3.343559844524396e-73" rpy="-0.1878841517866725 -0.20415792256215806 -2.985145932083857"/>
      <mass value="0.3783722704918923"/>
      <inertia ixx="0.003096273109058918" ixy="0.0" ixz="0.0" iyy="0.014231317923511927" iyz="0.0" izz="0.01156729141506052"/>
    </inertial>
  </link>
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.083811839386703 -0.35663156744264213 0.14167267268492012" rpy="3.1415926535897927 0.15258655172931412 -1.8794216921489133"/>
  </joint>
  <joint name="continuous1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.07252391173297151 0.11060361105201733 0.029270814978460957" rpy="1.1007896805548016 5.960464477539063e-08 -2.613076164640754e-59"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="268.4680756860067" velocity="46.94978323983938"/>
  </joint>
  <joint name="bracket2_mount" type="fixed">
    <parent link="link1"/>
    <child link="bracket2"/>
    <origin xyz="-0.01922143503357443 -0.11998995227870896 -0.12032287512351916" rpy="1.3565076685554183e-116 0.6 2.896960695521252"/>
  </joint>
  <joint name="continuous2" type="continuous">
    <parent link="bracket2"/>
    <child link="link2"/>
    <origin xyz="-0.35970998559249523 -0.24447947207963644 6.103515625e-05" rpy="-1.5 1.5 1.1400403912630447e-281"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="123.77020589061553" velocity="64.82029964696937"/>
  </joint>
  <joint name="continuous3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.7851319569405173e-228 0.1291000796991063 0.32565963528903275" rpy="0.9844902355406404 1e-07 0.38007630354774813"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="8.0" velocity="32.884481664363236"/>
  </joint>
  <joint name="continuous4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.29191530972492685 0.05 0.032173974984701315" rpy="2.141592653589793 -3.1023890854443364e-19 1.696999729634526"/>
    <axis xyz="0.7198222403799706 0.6941584417511323 -4.2968094013006805e-217"/>
    <limit effort="158.62325227328336" velocity="33.5150455438162"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link4"/>
    <child link="end_effector"/>
    <origin xyz="5.1181051491099005e-182 0.16035624247831887 -7.076399028842885e-33" rpy="1.9309623064009518 -1.8034924895893174 -2.756654650480221"/>
  </joint>
</robot>
