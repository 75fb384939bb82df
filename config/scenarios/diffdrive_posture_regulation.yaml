description: |
  diffdrive posture regulation in polar coordinates (003 §11.6.2, eqs. (11.81)-(11.82), Fig. S11.5):
  from (x, y, theta) = (-1, 1, 0) to the origin with k1 = 1, k2 = 3, k3 = 2; the controller closes the
  loop on the odometry (Runge-Kutta, Ts = 0.01 s); `--set sim.rate_hz=10.0` gives the Ts = 0.1 s run
  of Fig. S11.6. The kinematic base is integrated exactly per step (ground_truth/odom).
robot: diffdrive
duration: 12.0
record: [/joint_states, /odom, /ground_truth/odom, /cmd_vel]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [-1.0, 1.0, 0.0]}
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
    parameters:
      law: posture_regulation
      goal: [0.0, 0.0, 0.0]
      gains: {k1: 1.0, k2: 3.0, k3: 2.0}
    required: true
