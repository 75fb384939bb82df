# Robot description for rc2: the URDF holds kinematics, inertias and limits; this file adds what a
# URDF cannot say. Loaded by rc2_core.robots.load_robot_spec (validated there).
# planar_2r with elastic joints (002 §5.8.3): the links of planar_2r.urdf, each driven by a motor through a
# torsional spring; the motor inertia seen on the joint side is B_m = gear_ratio^2 rotor_inertia (002
# eq. (49)): (0.5, 0.2) kg m^2. The simulator builds its elastic transmission from this block (sim
# parameters elastic.* override it) and publishes motor_states; elastic_pd_gravity takes K from it.
urdf: planar_2r.urdf
base: fixed            # fixed | mobile
command_mode: torque   # torque | velocity (default; the simulator can override it)
ee_frame: tip          # end-effector / tip frame name in the URDF
plane: xz              # planar arms move in the world x-z plane (gravity -z)
viscous_friction: [0.0, 0.0]   # [N m s/rad or N s/m] per joint, default 0 (scenarios may set it)
elastic:
  stiffness: [400.0, 400.0]       # K [N m/rad]
  rotor_inertia: [5.0e-5, 2.0e-5]  # I_m [kg m^2]
  gear_ratio: [100.0, 100.0]      # n_r
  motor_damping: [0.0, 0.0]       # F_m [N m s/rad]
