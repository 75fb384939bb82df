description: |
  planar_2r iterative learning of gravity compensation (002 eqs. (82)-(83)): u_i = gamma Kp e - Kd qd
  + u_{i-1}, the feed-forward updated each time the arm comes to rest. Th. 3: lambda_min(Kp) = 150 >
  alpha = 18.2 N m/rad (max ||dg/dq|| of planar_2r) and gamma = 2 >= 2: zero final error.
robot: planar_2r
duration: 5.0
record: [/joint_states, /joint_commands, controller/reference, /diagnostics]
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
      law: ilc_gravity
      gains: {kp: [150.0, 150.0], kd: [20.0, 20.0], gamma: 2.0, rest_velocity: 0.001, rest_time_s: 0.05}
      setpoint: {position: [0.6, 0.4]}
    required: true
