<?xml version="1.0"?>
<!-- A two-link arm in a vertical plane (shoulder and elbow pitch about +y, links along +x at q = 0, gravity along -z):
     0.40 m upper arm of 2.0 kg and 0.35 m forearm of 1.2 kg (uniform tubes of 40 mm diameter), a 0.3 kg gripper at
     the wrist, effort limits of a small geared drive. Written for the pick-and-place example (specs/examples/
     arm-pick-place-payload.yaml); the proportions follow the 2-joint arm of Marchal et al. 2024, whose own
     masses and lengths are not used. -->
<robot name="two-link-arm">
  <link name="base_link"/>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.02687" iyz="0" izz="0.02687"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.01237" iyz="0" izz="0.01237"/>
    </inertial>
  </link>
  <link name="gripper">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="120" velocity="4"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="2.6" effort="60" velocity="5"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="forearm"/>
    <child link="gripper"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="gripper"/>
    <child link="end_effector"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
</robot>
