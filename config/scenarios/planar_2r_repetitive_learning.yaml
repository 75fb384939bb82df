description: |
  planar_2r repetitive learning control (002 §13.5-13.6, eqs. (94)-(99)) with a 20 % mass error in the
  believed model: the same 0.8 s quintic motion is repeated in trials of 1 s. At the end of each trial the
  controller calls sim/reset (the robot is restarted at its initial state, exactly) and the law updates its
  feed-forward, v_{k+1} = alpha u'_k + beta v_k (eq. (94)), from the model-based v_1 of eq. (99). The
  contraction condition (95), max |beta - alpha W(jw)| < 1, is checked when the law is built, before the
  first trial. The tracking error shrinks trial by trial (the controller logs each trial's RMS error).
robot: planar_2r
duration: 5.1
record: [/joint_states, /joint_commands, controller/reference, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      # the controller answers state 0 only once the planner (a separate process) has published the
      # trajectory: allow for the planner's start-up and planning time, so that no step times out
      lockstep_timeout_s: 20.0
      initial_position: [-0.5, 0.8]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: quintic
      start.position: [-0.5, 0.8]
      goal.position: [0.5, 0.0]
      goal.duration_s: 0.8
      sample_period_s: 0.001
    required: true
  - module: controller
    name: controller
    parameters:
      law: repetitive_learning
      wait_for_trajectory: true
      model.mass_scale: [0.8]
      gains: {kp: [100.0, 50.0], kd: [30.0, 10.0], alpha: 1.0, beta: 1.0, period_s: 1.0, dt: 0.001}
      trials: {period_s: 1.0}
    required: true
