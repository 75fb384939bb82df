description: |
  planar_2r PD without gravity compensation (002 eq. (75)): starting at the set-point q_d = (0.5, 0.3),
  the arm sags under gravity and settles where Kp (q_d - q) = g(q) (002 section 10.2); the
  planar_2r_pid scenario adds the integral term that removes this error.
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.5, 0.3]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd
      gains: {kp: [400.0, 200.0], kd: [40.0, 30.0]}
      setpoint: {position: [0.5, 0.3]}
    required: true
