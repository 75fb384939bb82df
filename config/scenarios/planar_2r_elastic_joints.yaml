description: |
  planar_2r with elastic joints (002 §5.8.3: a spring K = 400 N m/rad between each motor and its link,
  motor inertias B_m = n_r^2 I_m = (0.5, 0.2) kg m^2, 002 eq. (49)) regulated by the course's controller for
  this case, PD on the motor side with gravity compensation: theta_d = q_d + K^-1 g(q_d),
  tau = Kp (theta_d - theta) - Kd theta_dot + g(q_d), from the motor states alone. The link reaches q_d
  but rings against the springs on the way, which the rigid model (M + B_m) under the same gains does not.
robot: planar_2r_elastic   # config/robots/planar_2r_elastic.yaml: planar_2r.urdf + its elastic: block
duration: 3.0
record: [/joint_states, /joint_commands, motor_states, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.0, 0.0]
      viscous_friction: [0.0, 0.0]
    required: true
  - module: controller
    name: controller
    parameters:
      law: elastic_pd_gravity
      gains: {kp: [200.0, 200.0], kd: [30.0, 15.0]}   # stiffness: the robot description's
      setpoint: {position: [0.8, -0.5]}
    required: true
