<?xml version="1.0"?>
<!-- A made-up SCARA arm on a vertical lift, for basplan's tests of prismatic and continuous
     joints: a prismatic lift along z, three revolute joints about z, a 0.1 m tool. -->
<robot name="scara-lift">
  <link name="base"/><link name="carriage"/><link name="upper"/><link name="fore"/><link name="hand"/><link name="tool"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="0.3"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="carriage"/><child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2.0"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 -1"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="hand"/><child link="tool"/>
    <origin xyz="0.1 0 -0.05" rpy="3.141592653589793 0 0"/>
  </joint>
</robot>
