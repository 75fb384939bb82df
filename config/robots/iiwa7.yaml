# Robot description for rc2: the URDF holds kinematics, inertias and limits; this file adds what a
# URDF cannot say. Loaded by rc2_core.robots.load_robot_spec (validated there).
urdf: iiwa7.urdf
base: fixed            # fixed | mobile
command_mode: torque   # torque | velocity (default; the simulator can override it)
ee_frame: tool         # flange frame (0.045 m beyond link 7)
plane: ""              # spatial arm
viscous_friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N m s/rad] per joint, default 0 (scenarios may set it)
