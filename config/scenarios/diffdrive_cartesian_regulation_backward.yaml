description: |
  diffdrive Cartesian regulation with backward motion (003 §11.6.2, eq. (S11.6)): from
  (x, y, theta) = (1, 0.3, 0.2) the origin lies behind the robot (pointing error gamma obtuse,
  n^T e_p < 0), so the law drives backward all the way, v = k1 n^T e_p < 0, omega =
  k2 (gamma - sign(gamma) pi); k1 = 1, k2 = 3. Only the position is regulated. Perfect localisation
  (the controller reads ground_truth/odom).
robot: diffdrive
duration: 6.0
record: [/joint_states, /ground_truth/odom, /cmd_vel]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [1.0, 0.3, 0.2]}
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: cartesian_regulation_backward
      goal: [0.0, 0.0, 0.0]
      gains: {k1: 1.0, k2: 3.0}
    required: true
