<?xml version="1.0"?>
<!--
  pendulum: one actuated revolute joint, thin uniform rod l = 2 m, m = 10 kg,
  CoM at l/2 = 1 m, inertia about the CoM m l^2 / 12 = 3.3333 kg m^2 (m l^2 / 3 = 13.333 about the joint),
  effort limit 200 N m. Angle 0 = hanging down (rod along world -z); the axis is world -y, so a
  positive angle swings the rod towards +x; pi is upright. Gravity torque g(q) = m g (l/2) sin q.
-->
<robot name="pendulum">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="rod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-12.566370614359172" upper="12.566370614359172" effort="200" velocity="20"/>
  </joint>
  <link name="rod">
    <inertial>
      <origin xyz="0 0 -1.0" rpy="0 0 0"/><mass value="10.0"/>
      <inertia ixx="3.3333333333333335" ixy="0" ixz="0" iyy="3.3333333333333335" iyz="0" izz="1e-6"/>
    </inertial>
    <visual><origin xyz="0 0 -1.0"/><geometry><box size="0.05 0.05 2.0"/></geometry></visual>
    <collision><origin xyz="0 0 -1.0"/><geometry><box size="0.05 0.05 2.0"/></geometry></collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="rod"/><child link="tip"/><origin xyz="0 0 -2.0" rpy="0 0 0"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
</robot>
