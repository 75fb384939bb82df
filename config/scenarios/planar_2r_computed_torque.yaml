description: |
  planar_2r computed torque (002 eq. (87)) on the exact model, tracking a 2 s quintic from (0, 0) to
  (1.0, 0.5) that starts 0.1/-0.05 rad away from the arm: the error obeys e'' + Kd e' + Kp e = 0,
  Kp = 100, Kd = 20 (critically damped, omega = 10 rad/s), compared with its analytic solution.
  Override controller.law=robust (and controller.model.mass_scale=0.8) for the robust comparison,
  or use planar_2r_computed_torque_mass_error.
robot: planar_2r
duration: 2.5
record: [/joint_states, /joint_commands, controller/reference, /joint_trajectory]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [-0.1, 0.05]
      viscous_friction: [0.0, 0.0]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: quintic
      start: {position: [0.0, 0.0]}
      goal: {position: [1.0, 0.5], duration_s: 2.0}
    required: true
  - module: controller
    name: controller
    parameters:
      law: computed_torque
      wait_for_trajectory: true
      gains: {kp: [100.0, 100.0], kd: [20.0, 20.0]}
    required: true
