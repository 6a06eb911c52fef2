<?xml version="1.0"?>
<!-- KUKA LBR iiwa 7 R800, written for basplan's tests from the joint origins and axes of
     lbr-stack/lbr_fri_ros2_stack lbr_description/urdf/iiwa7/iiwa7_description.xacro (link_0 to link_ee),
     limits from KUKA's specification as in that package's iiwa7/joint_limits.yaml. Kinematics only. -->
<robot name="iiwa7">
  <link name="world"/>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="link_0"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="link_0"/>
  <link name="link_1"/>
  <joint name="A1" type="revolute">
    <parent link="link_0"/><child link="link_1"/>
    <origin xyz="0 0 0.1475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" effort="200" velocity="1.7104226670"/>
  </joint>
  <link name="link_2"/>
  <joint name="A2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0 -0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" effort="200" velocity="1.7104226670"/>
  </joint>
  <link name="link_3"/>
  <joint name="A3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" effort="200" velocity="1.7453292520"/>
  </joint>
  <link name="link_4"/>
  <joint name="A4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="0 0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" effort="200" velocity="2.2689280276"/>
  </joint>
  <link name="link_5"/>
  <joint name="A5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0 -0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597284" upper="2.9670597284" effort="200" velocity="2.4434609528"/>
  </joint>
  <link name="link_6"/>
  <joint name="A6" type="revolute">
    <parent link="link_5"/><child link="link_6"/>
    <origin xyz="0 -0.0707 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951024" upper="2.0943951024" effort="200" velocity="3.1415926536"/>
  </joint>
  <link name="link_7"/>
  <joint name="A7" type="revolute">
    <parent link="link_6"/><child link="link_7"/>
    <origin xyz="0 0.0707 0.091" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261910" upper="3.0543261910" effort="200" velocity="3.1415926536"/>
  </joint>
  <link name="link_ee"/>
  <joint name="joint_ee" type="fixed"><parent link="link_7"/><child link="link_ee"/><origin xyz="0 0 0.035" rpy="0 0 0"/></joint>
</robot>
