description: >-
  001 Task 4 on trajectory B: task-space P control through the inverse Jacobian,
  xdot_c = xdot_ref + Kp (x_ref - x) with Kp = 50 (001 eqs. (27)-(31)), through the PD velocity loop
  (velocity_pd), joint stops -60..60 deg and -90..90 deg (001 eq. (25)). Joint 2 hits its stop
  mid-way; once the line is reachable again the position feedback brings the tip back onto it and
  to the goal (001 Fig. 20).
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity_pd
      initial_position: [-0.5610465671321021, 0.9581921787462744]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_cartesian
      gains:
        path: task_line
        goal: [0.6, 1.2]
        duration: 2.0
        kp: [50.0]
        inverse: dls
        q_min: [-1.0471975511965976, -1.5707963267948966]
        q_max: [1.0471975511965976, 1.5707963267948966]
    required: true
