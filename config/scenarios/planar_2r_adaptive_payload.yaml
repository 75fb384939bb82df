description: |
  planar_2r adaptive control (Slotine-Li, 002 eqs. (110)-(111)) with an unknown payload: the simulated
  arm is planar_2r_payload (1.5 kg point mass at the tip), the controller believes planar_2r and
  adapts the payload mass from 0 along an exciting multi-point trajectory (003 Problem 8.14). The
  estimate is published on controller/estimate.
robot: planar_2r
duration: 5.0
record: [/joint_states, /joint_commands, controller/reference, controller/estimate]
nodes:
  - module: sim
    name: sim
    parameters:
      robot: planar_2r_payload
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.0, 0.0]
      viscous_friction: [0.0, 0.0]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: spline
      start: {position: [0.0, 0.0]}
      waypoints:
        positions: [0.0, 0.0, 0.8, 0.6, -0.3, 1.2, 0.6, -0.6, 0.0, 0.8, 0.9, 0.2, 0.3, -0.4]
        times: [0.0, 0.7, 1.4, 2.1, 2.8, 3.5, 4.2]
    required: true
  - module: controller
    name: controller
    parameters:
      law: adaptive
      wait_for_trajectory: true
      gains: {kp: [100.0, 100.0], kd: [20.0, 20.0], gamma: [5.0], parameters: payload, initial_payload: 0.0}
    required: true
