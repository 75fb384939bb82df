description: |
  diffdrive parking manoeuvre through flat outputs (003 §11.5, eqs. (11.45)-(11.48), Solution 11.8,
  Fig. S11.1): mobile_planner method flat from (0, 0, 0) to (2, 1, pi/2) with k = 1 timed over
  5 s (rest-to-rest cubic, eq. (11.40)); mobile_controller tracks it with tracking_nonlinear and
  regulates the posture to the last pose afterwards (hold_at_end). Perfect localisation.
robot: diffdrive
duration: 6.0
record: [/joint_states, /ground_truth/odom, /cmd_vel, /plan]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [0.0, 0.0, 0.0]}
    required: true
  - module: rc2_planning.nodes.mobile_planner_node
    name: mobile_planner
    remaps: {odom: ground_truth/odom}
    parameters:
      method: flat
      k: 1.0
      start: [0.0, 0.0, 0.0]
      goal: [2.0, 1.0, 1.5707963267948966]
      duration_s: 5.0
      v_max: 1.0
      omega_max: 5.0
      wheel_speed_limit: 20.0
      sample_period_s: 0.01
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: tracking_nonlinear
      gains: {zeta: 0.7, b: 10.0}
      hold_at_end: true
      wait_for_plan: true  # start with the plan, whatever the discovery order
      goal_tolerance: 0.005
      goal_angle_tolerance: 0.01
    required: true
