description: |
  iiwa7 6-D Cartesian feedback linearisation (law pose_fl, 002 eqs. (120)-(124) with a quaternion
  orientation error): the tool moves to p_d = (0.55, 0.15, 0.55) while its orientation is held at
  the start orientation (no setpoint.orientation given). No gains given: the controller derives them
  from the sampling rate: Kp = 400, Kd = 40, null-space damping 40 [1/s].
robot: iiwa7
duration: 2.0
record: [/joint_states, /joint_commands, controller/reference, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pose_fl
      setpoint: {pose: [0.55, 0.15, 0.55]}
    required: true
