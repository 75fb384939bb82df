description: |
  planar_2r Cartesian feedback linearisation (002 eqs. (120)-(124)): the tip goes from q = (0.3, 0.6)
  to p_d = (0.9, 0.8) with p'' = a = Kp e + Kd e' (Kp = 100, Kd = 20). With controller.circle.center /
  radius / period_s set, it tracks a circle (p''_d feed-forward, eq. (123)).
robot: planar_2r
duration: 2.0
record: [/joint_states, /joint_commands, controller/reference, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.3, 0.6]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: cartesian_fl
      gains: {kp: [100.0], kd: [20.0]}
      model: {viscous_friction: [0.1, 0.1]}
      setpoint: {pose: [0.9, 0.0, 0.8]}
    required: true
