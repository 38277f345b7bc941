<?xml version="1.0"?>
<!-- The arm of compact4.xml as URDF (kinematics only: same frames, axes, limits in rad).
     The tests check that both files give the same chain. -->
<robot name="compact4">
  <link name="world"/>
  <link name="base_yaw"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="wrist"/>
  <link name="tip"/>
  <joint name="yaw" type="revolute">
    <parent link="world"/><child link="base_yaw"/>
    <origin xyz="0.1 0 0.5" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="10" velocity="2"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="base_yaw"/><child link="upper_arm"/>
    <origin xyz="0 0 0.046" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.020 0 0.150" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.6179938779914944" upper="0.17453292519943295" effort="10" velocity="2"/>
  </joint>
  <joint name="roll" type="continuous">
    <parent link="forearm"/><child link="wrist"/>
    <origin xyz="0.040 0 -0.020" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="wrist"/><child link="tip"/>
    <origin xyz="0.120 0 0" rpy="0 0 0"/>
  </joint>
</robot>
