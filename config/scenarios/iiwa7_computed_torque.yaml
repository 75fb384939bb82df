description: |
  iiwa7 computed torque (002 eq. (87)) on the exact model, tracking a 1.5 s quintic that starts where
  the arm is. No gains given: the controller derives them (rc2_control.gains.derive_gains: acceleration
  units, omega = 20 rad/s, zeta = 1 -> Kp = 400, Kd = 40 on every joint); the uniform planar
  defaults on torque-unit laws would diverge on this arm (wrist inertia ~1e-3 kg m^2).
robot: iiwa7
duration: 2.0
record: [/joint_states, /joint_commands, controller/reference, /joint_trajectory]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: quintic
      start: {position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]}
      goal: {position: [0.5, 0.3, 0.2, -1.6, -0.1, 1.1, 0.6], duration_s: 1.5}
    required: true
  - module: controller
    name: controller
    parameters:
      law: computed_torque
      wait_for_trajectory: true
    required: true
