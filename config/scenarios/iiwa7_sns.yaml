description: >-
  iiwa7, velocity-commanded, moves its tool 0.1 m (to p_d = (0.62, 0.06, 0.55)) holding its
  orientation (law pose_clik, K = 20 1/s) with every joint bounded to 0.2 rad/s by the controller's
  velocity_limit gain (the URDF allows 10 rad/s; the plain pseudo-inverse would ask ~4.7 rad/s at the
  start). SNS (002 §2.6) saturates joints in the null space and scales the task when that is not
  enough, so the pose is still reached, later.
robot: iiwa7
duration: 1.5
record: [/joint_states, /joint_commands, controller/ee_pose, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      command_mode: velocity
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pose_clik
      gains:
        kp: [20.0]
        resolution: sns
        velocity_limit: [0.2]
      setpoint: {pose: [0.62, 0.06, 0.55]}
    required: true
