<?xml version="1.0"?>
<!-- A planar three-joint arm in a vertical plane (the example of issue 15): three uniform rods
     along their link's x axis, joint axes horizontal (-y: q = 0 points along +x, q > 0 lifts
     against gravity -z). Rod i has length L_i and mass m_i; its COM is at L_i/2 and its inertia
     about the COM is m_i L_i^2 / 12 about the two axes across the rod (iyy, izz) and zero along
     it (a thin rod). L = (0.5, 0.4, 0.3) m, m = (2.0, 1.5, 1.0) kg: chosen for the example, not
     a real arm. Effort limits 60, 40, 20 N m; viscous damping 0.05 N m s/rad per joint. -->
<robot name="planar3">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="60" velocity="10"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.041666666666666664" iyz="0" izz="0.041666666666666664"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="40" velocity="10"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="20" velocity="10"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
  </link>
  <joint name="tool" type="fixed">
    <parent link="link3"/>
    <child link="tool0"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
