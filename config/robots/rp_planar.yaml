# Robot description for rc2: the URDF holds kinematics, inertias and limits; this file adds what a
# URDF cannot say. Loaded by rc2_core.robots.load_robot_spec (validated there).
urdf: rp_planar.urdf
base: fixed            # fixed | mobile
command_mode: torque   # torque | velocity (default; the simulator can override it)
ee_frame: tip          # end-effector / tip frame name in the URDF
plane: xz              # planar arms move in the world x-z plane (gravity -z)
viscous_friction: [0.0, 0.0]   # [N m s/rad or N s/m] per joint, default 0 (scenarios may set it)
