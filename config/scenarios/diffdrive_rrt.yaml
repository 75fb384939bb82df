description: >-
  003 Fig. S12.4: RRT with motion primitives for the diffdrive (unicycle). motion_planner in base mode
  (unicycle_rrt) grows a tree from (0, 0, 0) with six primitives (v = +-0.5 m/s, omega = 0, +-1 rad/s,
  each held 1 s, integrated exactly as arcs) among three upright cylinders (the figure's obstacles are
  lost; rc2_planning.motion_problems.fig_s12_4_obstacles()), grown by 0.3 m (the 0.25 m disc enclosing
  the footprint + 5 cm for tracking), until a node is within 0.2 m of (4, 0); the branch is published on
  /plan (nav_msgs/Path, a pose every 0.02 s, from t = 0.02 s, the first step the base can answer; 50 Hz) and
  mobile_controller tracks it (tracking_nonlinear, 003 eqs. (11.74)-(11.75)) on the kinematic base. Seed 4: 15 primitives (two
  reversals), 15 s.
  Plots: python -m rc2_bringup.plots_planning BAG OUT --planner unicycle.
robot: diffdrive
duration: 16.0
record: [/ground_truth/odom, /cmd_vel, /plan, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 50.0
      mobile: {initial_pose: [0.0, 0.0, 0.0]}
      obstacles: [a, b, c]
      obstacle: &obstacles
        a: {shape: cylinder, position: [1.5, 0.0, 0.25], radius: 0.4, length: 0.5}
        b: {shape: cylinder, position: [2.8, 0.9, 0.25], radius: 0.35, length: 0.5}
        c: {shape: cylinder, position: [2.8, -0.9, 0.25], radius: 0.35, length: 0.5}
    required: true
  - module: rc2_planning.nodes.motion_planner_node
    name: motion_planner
    joint_states_subscriber: true   # start_gate: the sim starts once the plan is out
    parameters:
      mode: base
      base_planner: unicycle_rrt
      seed: 4
      max_iterations: 4000
      goal_bias: 0.1
      robot_radius: 0.3
      primitive_speed: 0.5
      primitive_turn_rate: 1.0
      primitive_duration_s: 1.0
      bounds: [-1.0, 5.0, -2.0, 2.0]
      goal_tolerance: 0.2
      sample_period_s: 0.02
      start_time_s: 0.02
      start_gate: true
      obstacles: [a, b, c]
      obstacle: *obstacles
      start: {position: [0.0, 0.0, 0.0]}
      goal: {position: [4.0, 0.0]}
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: tracking_nonlinear
      gains: {zeta: 0.7, b: 10.0}
      hold_at_end: true
      wait_for_plan: true  # the plan's first pose is stamped for the first step: start with it
    required: true
