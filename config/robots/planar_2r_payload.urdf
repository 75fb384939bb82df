<?xml version="1.0"?>
<!--
  planar_2r_payload: planar_2r carrying a 1.5 kg point payload at the tip (link "payload", fixed at
  the tip frame), the "unknown payload" of the adaptive-control scenario (002 section 14; 003
  Problem 8.14). Everything else is planar_2r, whose description follows.
  planar_2r: the 2R arm of 001_2ecc37e68e51603c.txt (Task 1).
  Parameters (the one place they are stated; config/robots/planar_2r.yaml adds friction and modes):
    L1 = 1.0 m, L2 = 0.6 m, m1 = m2 = 1 kg, uniform thin links:
    CoM at mid-link (rc1 = 0.5 m, rc2 = 0.3 m), inertia about the joint axis through the CoM
    Izz_i = m_i L_i^2 / 12  (I1 = 0.083333..., I2 = 0.03 kg m^2).
  Conventions: the arm moves in the world x-z plane (vertical), gravity is world -z; both joint
  axes are world -y, so a positive angle turns a link from +x towards +z (counter-clockwise in the
  plane seen with x right and z up); q = 0 puts both links along +x.
  The "planar Izz" of the course is the URDF iyy here (rotation about the y axis).
-->
<robot name="planar_2r_payload">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><cylinder radius="0.06" length="0.08"/></geometry><origin rpy="1.5707963267948966 0 0"/></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.04 0.04"/></geometry><material name="blue"><color rgba="0.2 0.3 0.8 1"/></material></visual>
    <collision><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.04 0.04"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
    <visual><origin xyz="0.3 0 0"/><geometry><box size="0.6 0.04 0.04"/></geometry><material name="orange"><color rgba="0.9 0.5 0.1 1"/></material></visual>
    <collision><origin xyz="0.3 0 0"/><geometry><box size="0.6 0.04 0.04"/></geometry></collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="payload_joint" type="fixed">
    <parent link="tip"/><child link="payload"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="payload">
    <!-- point mass: inertia 1e-9 (pybullet needs a non-zero diagonal; negligible next to link2's 0.03) -->
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <visual><geometry><sphere radius="0.05"/></geometry><material name="grey"><color rgba="0.4 0.4 0.4 1"/></material></visual>
  </link>
</robot>
