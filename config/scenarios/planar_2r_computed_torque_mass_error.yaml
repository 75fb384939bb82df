description: |
  planar_2r_computed_torque with a 20 % mass error: the controller believes every link 0.8 times as
  heavy as it is. Plain computed torque (002 eq. (87)) then tracks with a visible error;
  --set controller.law=robust (003 robust control with boundary layer, rho = 70 as
  in 003 Problem 8.13, eps = 0.01 sized for the 1 kHz loop) keeps a smaller one.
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
      model: {mass_scale: [0.8]}
      gains: {kp: [100.0, 100.0], kd: [20.0, 20.0], rho: 70.0, epsilon: 0.01}
    required: true
