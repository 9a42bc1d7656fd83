<?xml version="1.0"?>
<!-- Universal Robots UR5 as a URDF for settle (issue 15), in the Denavit-Hartenberg frames of
     Universal Robots' article "DH parameters for calculations of kinematics and dynamics"
     (universal-robots.com, support article for the UR5, CB3 series):
       d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 m,
       alpha = (pi/2, 0, 0, pi/2, -pi/2, 0);
       link masses 3.7, 8.393, 2.33, 1.219, 1.219, 0.1879 kg;
       centres of mass in DH frame i: (0, -0.02561, 0.00193), (0.2125, 0, 0.11336),
       (0.15, 0, 0.0265), (0, -0.0018, 0.01634), (0, 0.0018, 0.01634), (0, 0, -0.001159) m.
     Joint i's origin is Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i) from link i-1 and it turns about z,
     so link i's frame is DH frame i before its Tx(a_i) Rx(alpha_i): each <inertial> origin is
     that transform of the published COM, with rpy = (alpha_i, 0, 0).
     Effort limits 150, 150, 150, 28, 28, 28 N m: the UR5's rated joint torques (base, shoulder,
     elbow: size 3 joints; wrists: size 1), as in ROS-Industrial's ur_description.
     Universal Robots publishes no inertia tensors. Each link's is that of a solid cylinder of
     radius 0.06 m about its COM, along DH x for the two long links (lengths 0.425 and
     0.39225 m) and along DH z for the others (length 0.12 m; 0.04 m for the flange): an
     approximation, in the spirit of ur_description's, not a published number. -->
<robot name="ur5">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.089159" rpy="0.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 -0.0019300000000000016 -0.02561" rpy="1.5707963267948966 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.00777" ixy="0" ixz="0" iyy="0.00777" iyz="0" izz="0.00666"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.2125 0.0 0.11336" rpy="0.0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.0151074" ixy="0" ixz="0" iyy="0.13388583541666668" iyz="0" izz="0.13388583541666668"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="-0.425 0.0 0.0" rpy="0.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="-0.24225 0.0 0.0265" rpy="0.0 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.004194" ixy="0" ixz="0" iyy="0.03197149546875" iyz="0" izz="0.03197149546875"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="-0.39225 0.0 0.10915" rpy="0.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.15"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 -0.01634 -0.0017999999999999989" rpy="1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 -0.09465 5.795640976964849e-18" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.15"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.01634 -0.0017999999999999989" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 0.0823 5.039421578491359e-18" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.15"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 -0.001159" rpy="0.0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="0.0001941633333333333" ixy="0" ixz="0" iyy="0.0001941633333333333" iyz="0" izz="0.00033822"/>
    </inertial>
  </link>
  <joint name="flange" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
