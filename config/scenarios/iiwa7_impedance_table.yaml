description: |
  iiwa7 6-D Cartesian impedance (002 §17, impedance_pose: translation and orientation) pressing on
  a table of 5000 N/m, 50 N s/m, 1 cm below the tool: the set-point is 5 cm below the start, so the
  tool rests at r_E = (K_m + K_e)^-1 (K_m r_d + K_e r_e) (z = 0.48821 m, 18.2 N) with the
  orientation it started with (the contact at the tool origin has no moment).
robot: iiwa7
duration: 2.0
record: [/joint_states, /joint_commands, ft_sensor/wrench, ground_truth/contact, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
      initial_position: [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]   # tool at (0.68054, 0, 0.50185)
      contact:
        model: explicit
        surfaces: [table]
        surface:
          table: {shape: plane, position: [0.0, 0.0, 0.49184703], stiffness: 5000.0, damping: 50.0}
      ft_sensor: {link: tool}
    required: true
  - module: controller
    name: controller
    parameters:
      law: impedance_pose
      gains: {mass: [5.0], kd: [100.0], kp: [500.0], inertia: [0.5], kd_rot: [10.0], kp_rot: [50.0]}
      setpoint: {pose: [0.680538756, 0.0, 0.45184703]}
    required: true
