description: |
  planar_2r through four waypoints on a cubic spline with continuous acceleration, at rest at both
  ends through the two virtual points of 003 Problem 4.4; the controller applies inverse-dynamics
  feed-forward + PD (002 eq. (85)) and waits for the trajectory (deterministic lockstep run).
robot: planar_2r
duration: 4.5
record: [/joint_states, /joint_commands, controller/reference, /joint_trajectory]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      # the controller answers state 0 only once the planner (a separate process) has published the
      # trajectory: allow for the planner's start-up and planning time, so that no step times out
      lockstep_timeout_s: 20.0
      initial_position: [0.0, 0.0]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: spline
      start.position: [0.0, 0.0]
      # four waypoints (k x n, flattened) at the times below; the start (0, 0) at t = 0 is prepended
      waypoints.positions: [0.6, 0.4,  1.2, -0.3,  0.5, -0.8,  0.9, 0.2]
      waypoints.times: [1.0, 2.0, 3.0, 4.0]
      sample_period_s: 0.001
    required: true
  - module: controller
    name: controller
    parameters:
      law: feedforward_pd
      wait_for_trajectory: true
      gains.kp: [400.0, 400.0]
      gains.kd: [40.0, 40.0]
    required: true
