<?xml version="1.0"?>
<!--
  diffdrive: a differential-drive (unicycle) mobile base with two driven wheels and a passive ball caster
  (003_e9a71f7c45153495.txt, Chapter 11 solutions: v = r (wR + wL) / 2, omega = r (wR - wL) / d,
  "where r is the wheel radius and d is the distance between the wheel centres").
  Parameters (the one place they are stated; config/robots/diffdrive.yaml repeats r and d as
  extra keys wheel_radius / axle_length for the nodes):
    wheel radius r = 0.05 m, axle length (distance between the wheel centres) d = 0.3 m,
    wheels: m = 0.5 kg solid discs 0.03 m wide, Iyy (spin) = m r^2 / 2 = 0.000625 kg m^2,
      Ixx = Izz = m (3 r^2 + w^2) / 12 = 0.0003500 kg m^2;
    chassis: 0.35 x 0.20 x 0.08 m box, m = 5 kg, centre 0.05 m behind and 0.03 m above the axle;
    caster: a frictionless ball (radius 0.025 m, fixed to the chassis, lateral friction 0) 0.15 m
      behind the axle, touching the ground when the wheels do.
  Frames (REP-103/105): base_link at the axle mid-point, x forward, y left, z up; it rests at
  z = r above the ground. left_wheel_joint at y = +d/2, right_wheel_joint at y = -d/2, both
  continuous about +y, so a positive wheel speed drives the base forward (+x).
  Limits: wheel effort 5 N m, velocity 20 rad/s (1 m/s); continuous joints have no position limit.
  Base type mobile (pybullet loads it with a free base); Pinocchio sees the wheels as the only joints.
-->
<robot name="diffdrive">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.05 0 0.03" rpy="0 0 0"/><mass value="5.0"/>
      <inertia ixx="0.019333333333333334" ixy="0" ixz="0" iyy="0.05370833333333333" iyz="0" izz="0.06770833333333333"/>
    </inertial>
    <visual><origin xyz="-0.05 0 0.03"/><geometry><box size="0.35 0.20 0.08"/></geometry><material name="blue"><color rgba="0.2 0.3 0.8 1"/></material></visual>
    <collision><origin xyz="-0.05 0 0.03"/><geometry><box size="0.35 0.20 0.08"/></geometry></collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="left_wheel"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="20"/>
  </joint>
  <link name="left_wheel">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.000625" iyz="0" izz="0.00035"/>
    </inertial>
    <visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="black"><color rgba="0.1 0.1 0.1 1"/></material></visual>
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="right_wheel"/>
    <origin xyz="0 -0.15 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="5" velocity="20"/>
  </joint>
  <link name="right_wheel">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.000625" iyz="0" izz="0.00035"/>
    </inertial>
    <visual><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="black"/></visual>
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/><child link="caster"/><origin xyz="-0.15 0 -0.025" rpy="0 0 0"/>
  </joint>
  <link name="caster">
    <contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
    <inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="2.5e-5" ixy="0" ixz="0" iyy="2.5e-5" iyz="0" izz="2.5e-5"/></inertial>
    <visual><geometry><sphere radius="0.025"/></geometry><material name="grey"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    <collision><geometry><sphere radius="0.025"/></geometry></collision>
  </link>
</robot>
