description: |
  planar_2r Cartesian regulation with J^T PD + gravity (002 eq. (118)): the tip goes from
  q = (0.3, 0.6) to p_d = (0.9, 0.8) in the course's plane (world x = 0.9, z = 0.8), avoiding the
  singularities of J (Th. 5). Override controller.law=cartesian_pd_variant for eq. (119), or set
  controller.circle.* (center, radius, period_s) to follow a circle.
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
      law: cartesian_pd
      gains: {kp: [1000.0], kd: [25.0]}
      setpoint: {pose: [0.9, 0.0, 0.8]}
    required: true
