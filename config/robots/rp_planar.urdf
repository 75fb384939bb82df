<?xml version="1.0"?>
<!--
  rp_planar: revolute joint q1 then a prismatic joint q2 along the link, vertical plane.
  Parameters: link 1 m1 = 2 kg, CoM on the joint-1 axis, Ic1 = 0.5 kg m^2 about it;
  link 2 m2 = 1.5 kg, Ic2 = 0.1 kg m^2 about its CoM, CoM dc2 = 0.2 m behind the tip along the link;
  the tip is at distance q2 from the joint-1 axis, q2 in [0.3, 1.5] m; q1 = 0 is the link along +x.
  Frames: joint2's child frame (link2) sits at the tip, so the CoM of link 2 is at x = -dc2 in it.
  Plane conventions as planar_2r: world x-z plane, gravity -z (g0 = 9.81 along -y of the plane),
  joint-1 axis -y (counter-clockwise positive), prismatic axis +x of link 1.
-->
<robot name="rp_planar">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/>
    </inertial>
    <visual><geometry><cylinder radius="0.08" length="0.1"/></geometry><origin rpy="1.5707963267948966 0 0"/></visual>
    <visual><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.06 0.06"/></geometry></visual>
  </link>
  <joint name="joint2" type="prismatic">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0.3" upper="1.5" effort="100" velocity="2"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.2 0 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual><origin xyz="-0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></visual>
    <collision><origin xyz="-0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
</robot>
