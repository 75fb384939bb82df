description: >-
  001 Task 5: Task 4's task-space P control plus the reactive force field of 001 eq. (35)
  (interact_limit 0.2 m, force_field_limit 0.01, force_field_constant 8, stop_limit 0.01 m,
  eqs. (32)-(37)). The tip runs a 2 s straight line from (1.444, -0.126) to (0.832, 1.188) m (both
  1.45 m from the base) whose midpoint is the centre of a round obstacle of radius 0.1 m known to the
  controller (the "sensor" of 001; the obstacle is not in the simulated world). The field pushes the
  tip outwards around it and the tip reaches the goal. Run the other way (swap start and goal) the
  field pushes towards the base, joint 2 reaches its 90 deg stop and the robot stops at the stop
  distance (001 Fig. 23). The robot is the ideal velocity-commanded one (command_mode velocity) at
  500 Hz: near the obstacle, with joint 2 on its stop, the field drives joint 1 at about 3 rad/s, and
  behind the PD velocity loop with its 100 N m torque limit the arm needs about 2 cm to brake, so it
  would stop 1.2 cm inside the obstacle instead of at the stop distance (measured with
  command_mode velocity_pd).
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity
      initial_position: [-0.4183531388131754, 0.9036457874986787]
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_obstacle_avoidance
      gains:
        path: task_line
        goal: [0.8316858327090169, 1.187770464219038]
        duration: 2.0
        kp: [50.0]
        inverse: dls
        q_min: [-1.0471975511965976, -1.5707963267948966]
        q_max: [1.0471975511965976, 1.5707963267948966]
        obstacle: [1.138084072471024, 0.5306973186174668]
        obstacle_radius: 0.1
        interact_limit: 0.2
        force_field_limit: 0.01
        force_field_constant: 8.0
        stop_limit: 0.01
    required: true
