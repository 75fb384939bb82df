description: >-
  planar_3r, velocity-commanded, moves its tip along a straight line from (1.2, 0.3) to (-0.4, 1.0) m
  with a nominal cubic timing of 2 s. The plain pseudo-inverse solution would need 1.7 rad/s; the
  joints are bounded to 1 rad/s by the controller's velocity_limit gain (the URDF allows 10 rad/s).
  SNS (002 §2.6) saturates joints in the null space and scales the path in time only where that is
  not enough, so the path is completed exactly, a little later.
robot: planar_3r
duration: 3.2
record: [/joint_states, /joint_commands, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 250.0
      command_mode: velocity
      initial_position: [-0.3001610506364097, 1.410105673842986, -1.1099446232065764]
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_sns
      gains:
        path: task_line
        goal: [-0.4, 1.0]
        duration: 2.0
        kp: [20.0]
        # The SNS bound is this controller gain, |q̇_i| <= 1 rad/s on every joint, not the URDF's
        # velocity limit (10 rad/s in config/robots/planar_3r.urdf): the plain pseudo-inverse path needs
        # only 1.7 rad/s, so the URDF bound would never be active and SNS would have nothing to do.
        # tests/integration/test_kinematic_scenarios.py checks /joint_commands against exactly 1 rad/s.
        velocity_limit: [1.0]
    required: true
