<?xml version="1.0"?>
<!--
  scara: the 4-DOF RRPR SCARA manipulator of 003_e9a71f7c45153495.txt (Problem 7.3 solution, "SCARA"
  around its line 1350; its dynamics is reused by the visual-servoing solutions of Chapter 10).
  Structure (as in 003): joints 1, 2 revolute about the vertical, joint 3 prismatic along the vertical,
  joint 4 revolute about the vertical. The arm (links 1, 2) is "the two-link planar arm of Sect. 7.3.2"
  moving in a horizontal plane, so gravity acts on the prismatic joint only: g = (0, 0, g3, 0) with
  g3 = (m3 + m4) g0 (003: "gravity contributes only to Joint 3 force, g3 = m3 g", m3 there being the
  whole load carried by joint 3); the inertia matrix couples joints 1, 2, 4 and the Christoffel
  symbols are those of the planar arm (003: c112 = c122 = -c211 = k).
  Parameters (the one place they are stated). 003 keeps only the symbols legible, so the numbers are
  chosen here: the planar-arm data of the book's two-link arm (Example 7.2: a = 1 m, CoM at mid-link,
  50 kg, 10 kg m^2 about the CoM), which also fits the camera start pose x_c(0) = [1 1 0.5 pi/4] of
  003's Chapter 10 SCARA solutions (reach sqrt(2) m < a1 + a2 = 2 m); motors (kr, Im) are not modelled.
    column height (joint-1 axis origin above the world origin) h0 = 1.0 m
    link 1: a1 = 1.0 m, m1 = 50 kg, CoM at a1/2, Izz about the CoM I1 = 10 kg m^2 (ixx = iyy = 10 too)
    link 2: a2 = 1.0 m, m2 = 50 kg, CoM at a2/2, I2 = 10 kg m^2
    link 3 (quill, prismatic): m3 = 10 kg, a 0.5 m rod whose CoM is 0.25 m above the quill frame,
      Izz = 0.05 kg m^2, ixx = iyy = m3 L^2 / 12 = 0.208333 kg m^2;
      q3 = d3 in [0, 0.4] m is the quill height: the quill frame is 0.4 m below the arm plane at
      q3 = 0 and in it at q3 = 0.4 (axis world +z, so g3 = +(m3 + m4) g0 = 117.72 N)
    link 4 (wrist/flange): m4 = 2 kg, CoM 0.05 m below the wrist frame, Izz = 0.01, ixx = iyy = 0.005 kg m^2
    tool frame ("tool", massless; camera mount point): 0.1 m below the wrist frame, z axis pointing
      down (rpy = (pi, 0, 0)), x along link 4's x; its yaw about world z is q1 + q2 + q4.
  Position of the tool: x = a1 c1 + a2 c12, y = a1 s1 + a2 s12, z = h0 - 0.4 + q3 - 0.1.
  Limits: q1, q2 in [-2.6, 2.6] rad, q4 in [-2 pi, 2 pi]; effort 1000, 500 N m, 500 N, 50 N m;
  velocity 3, 3 rad/s, 1 m/s, 6 rad/s.
-->
<robot name="scara">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><cylinder radius="0.12" length="1.0"/></geometry><material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><origin xyz="0 0 0.5"/><geometry><cylinder radius="0.12" length="1.0"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="1000" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="50.0"/>
      <inertia ixx="10.0" ixy="0" ixz="0" iyy="10.0" iyz="0" izz="10.0"/>
    </inertial>
    <visual><origin xyz="0.5 0 0.05"/><geometry><box size="1.0 0.12 0.08"/></geometry><material name="blue"><color rgba="0.2 0.3 0.8 1"/></material></visual>
    <collision><origin xyz="0.5 0 0.05"/><geometry><box size="0.8 0.12 0.08"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="500" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="50.0"/>
      <inertia ixx="10.0" ixy="0" ixz="0" iyy="10.0" iyz="0" izz="10.0"/>
    </inertial>
    <visual><origin xyz="0.5 0 -0.05"/><geometry><box size="1.0 0.1 0.08"/></geometry><material name="orange"><color rgba="0.9 0.5 0.1 1"/></material></visual>
    <collision><origin xyz="0.5 0 -0.05"/><geometry><box size="0.8 0.1 0.08"/></geometry></collision>
  </link>
  <joint name="joint3" type="prismatic">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="1.0 0 -0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.4" effort="500" velocity="1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/><mass value="10.0"/>
      <inertia ixx="0.20833333333333334" ixy="0" ixz="0" iyy="0.20833333333333334" iyz="0" izz="0.05"/>
    </inertial>
    <visual><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.025" length="0.5"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="50" velocity="6"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.01"/>
    </inertial>
    <visual><origin xyz="0 0 -0.05"/><geometry><box size="0.08 0.05 0.1"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 -0.05"/><geometry><box size="0.08 0.05 0.1"/></geometry></collision>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link4"/><child link="tool"/><origin xyz="0 0 -0.1" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="tool">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
</robot>
