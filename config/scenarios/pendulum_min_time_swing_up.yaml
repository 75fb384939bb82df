description: |
  The pendulum swings up rest-to-rest from hanging (0) to upright (pi) along a bang-coast-bang
  profile whose acceleration phases each last a quarter of the total time, in the minimum time
  its 200 N m effort limit allows (002 §21.0.4, §22.5.3; bisection on T with the model's inverse
  dynamics, closed form T* = 1.2165 s). The controller applies inverse-dynamics feed-forward + PD
  (002 eq. (85)) and waits for the trajectory (deterministic lockstep run).
robot: pendulum
duration: 2.0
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
      timing_law: bang_coast_bang
      accel_fraction: 0.25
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
