description: |
  diffdrive wheel speed saturation (003 Problems 11.4, 11.7): posture regulation with k1 = 3 towards
  (1.5, 0.5, 0) asks for up to ~5 m/s, far beyond the wheel limit (20 rad/s * r = 1 m/s); the
  simulator scales (v, omega) as a whole so that the fastest wheel turns at the limit and the
  curvature omega / v (hence the path) is kept. Perfect localisation.
robot: diffdrive
duration: 1.0
record: [/joint_states, /ground_truth/odom, /cmd_vel]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [0.0, 0.0, 0.0]}
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: posture_regulation
      goal: [1.5, 0.5, 0.0]
      gains: {k1: 3.0, k2: 3.0, k3: 2.0}
    required: true
