description: >-
  planar_3r commanded at joint-velocity level (ideal velocity tracking) with two prioritised tasks
  (002 §2.5): task 1 keeps link 2 vertical and pointing up (q1 + q2 = pi/2), task 2 makes the tip go
  once round a circle (centre (0.45, 0.55) m, radius 0.3 m, cubic timing over 4 s) that is compatible
  with task 1 everywhere (|tip - (0, 0.5)| stays within (0, 1) m: no algorithmic singularity). Both
  tasks have error feedback. The initial posture puts the tip on the circle's start point with
  link 2 vertical.
robot: planar_3r
duration: 4.5
record: [/joint_states, /joint_commands, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 250.0
      command_mode: velocity
      initial_position: [-0.6536455097700516, 2.224441836564948, -0.7840144894731972]
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_task_priority
      gains:
        path: circle
        center: [0.45, 0.55]
        radius: 0.3
        phase: 0.0
        turns: 1.0
        duration: 4.0
        kp: [50.0]
        angle_frame: link2
        angle: 1.5707963267948966
        angle_gain: 50.0
    required: true
