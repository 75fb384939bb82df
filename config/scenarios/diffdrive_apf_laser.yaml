description: >-
  003 Fig. S12.6: on-line planning with artificial potential fields from a laser scan. The diffdrive
  (a disc of radius rho = 0.25 m enclosing its footprint) drives from (0, 0, 0) to (4, 0) past two
  upright cylinders (ours: rc2_planning.motion_problems.fig_s12_6_obstacles()); the simulator's
  360-beam scan (every state, 50 Hz) gives each obstacle's nearest return, eta_i - rho enters the repulsive
  force of 003 eq. (12.15) (k_r = 0.02, eta_0 = 0.6 m), the attractive paraboloid (k_a = 1) pulls to
  the goal, and reactive_apf turns the total force into cmd_vel (turn towards it, drive along the
  heading, v <= 0.5 m/s). No map, no plan. Plot: python -m rc2_bringup.plots_planning BAG OUT --planner apf.
robot: diffdrive
duration: 13.0
record: [/ground_truth/odom, /cmd_vel, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 50.0
      mobile: {initial_pose: [0.0, 0.0, 0.0]}
      scan: {enabled: true, every: 1, beams: 360, range_max: 10.0}
      obstacles: [a, b]
      obstacle:
        a: {shape: cylinder, position: [2.0, 0.2, 0.25], radius: 0.35, length: 0.5}
        b: {shape: cylinder, position: [3.2, -0.6, 0.25], radius: 0.2, length: 0.5}
    required: true
  - module: rc2_planning.nodes.reactive_apf_node
    name: reactive_apf
    remaps: {odom: ground_truth/odom}
    parameters:
      goal: [4.0, 0.0]
      ka: 1.0
      kr: 0.02
      eta0: 0.6
      rho: 0.25
      v_max: 0.5
      omega_max: 2.0
      k_omega: 3.0
      goal_tolerance: 0.05
    required: true
