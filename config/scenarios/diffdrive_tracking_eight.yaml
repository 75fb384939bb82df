description: |
  diffdrive trajectory tracking of a figure eight (003 §11.6.1): mobile_planner method eight
  (a = 0.5 m, one lap in 8 s, centred at the origin, starting there heading pi/4) and the
  input/output linearising law tracking_io (eqs. (11.76)-(11.77), b = 0.2 m, k1 = k2 = 2 /s) from
  (0, -0.1, 0): the error of the point B decays as exp(-k t). Other laws:
  `--set mobile_controller.law=tracking_nonlinear` (gains zeta, b), `tracking_linear` (zeta, a),
  `tracking_chained` (k1, k2, k3). Perfect localisation (ground_truth/odom).
robot: diffdrive
duration: 8.0
record: [/joint_states, /ground_truth/odom, /cmd_vel, /plan]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [0.0, -0.1, 0.0]}
    required: true
  - module: rc2_planning.nodes.mobile_planner_node
    name: mobile_planner
    remaps: {odom: ground_truth/odom}
    parameters:
      method: eight
      start: [0.0, 0.0, 0.0]
      eight_size: 0.5
      eight_period_s: 8.0
      v_max: 1.0
      omega_max: 5.0
      sample_period_s: 0.01
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: tracking_io
      gains: {b: 0.2, k1: 2.0, k2: 2.0}
      wait_for_plan: true  # start with the plan, whatever the discovery order
    required: true
