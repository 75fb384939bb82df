# Robot description for rc2: the URDF holds kinematics, inertias and limits; this file adds what a
# URDF cannot say. Loaded by rc2_core.robots.load_robot_spec (validated there).
urdf: diffdrive.urdf
base: mobile           # free base in the simulator
command_mode: velocity # wheel speeds [rad/s] (left_wheel_joint, right_wheel_joint)
ee_frame: base_link    # the frame a mobile controller tracks
plane: ""
viscous_friction: [0.0, 0.0]   # [N m s/rad] per wheel, default 0
# extra keys (RobotSpec.extra), the unicycle parameters of config/robots/diffdrive.urdf:
wheel_radius: 0.05     # r [m]
axle_length: 0.3       # d [m], distance between the wheel centres (003 Chapter 11)
left_wheel_joint: left_wheel_joint
right_wheel_joint: right_wheel_joint
