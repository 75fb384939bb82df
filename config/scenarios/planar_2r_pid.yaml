description: |
  planar_2r PID (002 eq. (80), anti-windup): same arm, set-point and PD gains as planar_2r_pd_no_gravity,
  plus Ki: the integral term supplies the missing gravity torque and the error goes to zero.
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
      law: pid
      gains: {kp: [400.0, 200.0], kd: [40.0, 30.0], ki: [800.0, 400.0], i_limit: [50.0, 50.0]}
      setpoint: {position: [0.5, 0.3]}
    required: true
