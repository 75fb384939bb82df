description: >-
  001 Task 3, trajectory B: a straight tip line with cubic timing from (1.4, -0.3) to (0.6, 1.2) m in
  2 s, turned into joint references by the 2R inverse kinematics sampled at 0.01 s and differentiated
  (001 eq. (26)), sent as joint velocities through the PD velocity loop (velocity_pd). The joint
  stops -60..60 deg and -90..90 deg (001 eq. (25)) are enforced on the command. Mid-way the line needs
  q2 > 90 deg: joint 2 rests on its stop, and without position feedback the tip never gets back to
  the line nor to the goal (001 Fig. 15).
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, controller/reference, /diagnostics]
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
      law: kinematic_joint
      gains:
        path: task_line_ik
        goal: [0.6, 1.2]
        duration: 2.0
        reference_dt: 0.01
        elbow: 1
        kp: [0.0]
        q_min: [-1.0471975511965976, -1.5707963267948966]
        q_max: [1.0471975511965976, 1.5707963267948966]
    required: true
