<?xml version="1.0"?>
<!-- A 6-joint underwater arm with a spherical wrist (yaw, pitch, pitch, roll, pitch, roll),
     proportions of a Reach Bravo 7 without its jaw (reach ~0.8 m). Lengths and limits are
     estimates for a test model, not vendor data. Used for position + orientation paths. -->
<robot name="six_joint">
  <link name="world"/>
  <link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="l5"/><link name="l6"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="world"/><child link="l1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="30" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.046 0 0.120" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="30" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.293 0 0.040" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="0.3" effort="30" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.100 0 -0.020" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.05" upper="3.05" effort="10" velocity="2"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0.190 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="2"/>
  </joint>
  <joint name="j6" type="continuous">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0.060 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="l6"/><child link="tip"/>
    <origin xyz="0.090 0 0" rpy="0 0.3 0"/>
  </joint>
</robot>
