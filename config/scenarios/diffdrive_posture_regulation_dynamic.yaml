description: |
  diffdrive posture regulation (003 §11.6.2, eqs. (11.81)-(11.82), k1 = 1, k2 = 3, k3 = 2) on the
  dynamic base (mobile.fidelity: dynamic: pybullet multibody driven through wheel torques, wheel-ground
  friction mu = 1) from (-1, 1, 0) to the origin. The wheels slip (hardest in the first turn on the
  spot), so the loop is closed on the true posture (ground_truth/odom); the Runge-Kutta odometry,
  which assumes rolling without slip, runs beside it and measures the slip (its drift from the truth).
robot: diffdrive
duration: 12.0
record: [/joint_states, /odom, /ground_truth/odom, /cmd_vel]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [-1.0, 1.0, 0.0], fidelity: dynamic, friction: 1.0}
    required: true
  - module: rc2_control.nodes.odometry_node
    name: odometry
    joint_states_subscriber: true
    parameters:
      method: runge_kutta
      initial_pose: [-1.0, 1.0, 0.0]
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: posture_regulation
      goal: [0.0, 0.0, 0.0]
      gains: {k1: 1.0, k2: 3.0, k3: 2.0}
    required: true
