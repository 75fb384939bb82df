description: |
  planar_2r follows a planned quintic rest-to-rest motion (002 eq. (198), 003 Problem 4.1): the
  trajectory_planner plans q = (0, 0) -> (1.0, -0.5) in 2 s, sampled at the physics rate; the
  controller applies inverse-dynamics feed-forward + PD (002 eq. (85)). The controller waits for
  the trajectory before answering the first state, so the lockstep run is deterministic.
robot: planar_2r
duration: 3.0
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
      timing_law: quintic
      start.position: [0.0, 0.0]
      goal.position: [1.0, -0.5]
      goal.duration_s: 2.0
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
