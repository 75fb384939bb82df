description: |
  planar_2r regulation with PD + on-line gravity compensation (002 eq. (93)): from q = (0, 0) at
  rest to q_d = (0.8, -0.6); the arm reaches q_d within 1e-3 rad and V = 1/2 qd' M qd + 1/2 e' Kp e
  never increases (002 eqs. (69)-(70)). Kp = 200/100 > alpha = 18.2 N m/rad (Th. 2).
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.0, 0.0]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      gains: {kp: [200.0, 100.0], kd: [30.0, 20.0]}
      setpoint: {position: [0.8, -0.6]}
    required: true
