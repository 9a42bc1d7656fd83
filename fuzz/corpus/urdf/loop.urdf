<?xml version="1.0"?>
<!-- The paper's two-link arm (Section 5; MODEL.md §1) as a URDF: point masses m1 = 0.5 kg and
     m2 = 1.5 kg at the ends of links of lengths l1 = 1.0 m and l2 = 0.8 m, joint axes
     horizontal (-y, so that q = 0 points along +x and q1 > 0 lifts the arm against gravity -z).
     The paper's J1, J2 act on M's diagonal only: they are rotor inertias, given by the scenario
     (plant.armature), not here. Effort limits are the paper's ±30 N m. -->
<robot name="paper_two_link">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="30" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="30" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.8 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link1"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="30" velocity="100"/>
  </joint>
</robot>
