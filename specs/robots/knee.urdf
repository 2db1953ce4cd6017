<?xml version="1.0"?>
<!-- A knee joint for a recorded gait cycle: thigh fixed, shank and foot as one 3.5 kg body hanging from the knee
     (about 5 % of a 68.5 kg body, de Leva 1996), 0.43 m to the ankle. Flexion is positive about +y (the shank swings
     backward). The knee moment of the recording replaces this body's inverse dynamics; its inertia matters only to
     a MuJoCo validation, which pnsa does not run with measured torques. -->
<robot name="knee">
  <link name="thigh"/>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <link name="end_effector"/>
  <joint name="knee" type="revolute">
    <parent link="thigh"/>
    <child link="shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.3" effort="150" velocity="10"/>
  </joint>
  <joint name="ankle_joint" type="fixed">
    <parent link="shank"/>
    <child link="end_effector"/>
    <origin xyz="0 0 -0.43" rpy="0 0 0"/>
  </joint>
</robot>
