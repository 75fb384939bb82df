# Robot description for rc2: the URDF holds kinematics, inertias and limits; this file adds what a
# URDF cannot say. Loaded by rc2_core.robots.load_robot_spec (validated there).
urdf: scara.urdf
base: fixed            # fixed | mobile
command_mode: torque   # torque | velocity (default; the simulator can override it)
ee_frame: tool         # tool frame below the wrist, z down: the camera mount point
plane: ""              # spatial arm (links 1, 2 move in a horizontal plane)
viscous_friction: [0.0, 0.0, 0.0, 0.0]   # [N m s/rad, N m s/rad, N s/m, N m s/rad], default 0
