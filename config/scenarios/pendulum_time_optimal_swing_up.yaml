description: |
  The pendulum swings up rest-to-rest from hanging (0) to upright (pi) along the straight joint path
  in the true minimum time its 200 N m effort limit allows: the time-optimal timing of the path
  (rc2_planning.topp, timing_law time_optimal) is bang-bang in torque, +200 N m then -200 N m with
  the switch at q = pi/2 + m g (l/2) / tau_max, and takes 0.9363 s (0.9366 s on the default grid of
  1000 intervals, against 1.2165 s for the best bang-coast-bang law of
  pendulum_min_time_swing_up). The planned torque never exceeds the limit between samples. The
  controller applies inverse-dynamics feed-forward + PD (002 eq. (85)) and waits for the trajectory.
robot: pendulum
duration: 1.5
record: [/joint_states, /joint_commands, controller/reference, /joint_trajectory]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      # the controller answers state 0 only once the planner (a separate process) has published the
      # trajectory: allow for the planner's start-up and planning time, so that no step times out
      lockstep_timeout_s: 20.0
      initial_position: [0.0]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: time_optimal
      minimize_time: true
      start.position: [0.0]
      goal.position: [3.141592653589793]
      sample_period_s: 0.001
    required: true
  - module: controller
    name: controller
    parameters:
      law: feedforward_pd
      wait_for_trajectory: true
      gains.kp: [2000.0]
      gains.kd: [300.0]
    required: true
