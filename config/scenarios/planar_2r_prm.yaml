description: >-
  003 Fig. S12.3: the planar_2r arm plans with a PRM (200 samples, at most 10 neighbours no farther
  than 1.5 rad on the configuration torus, dense check every 0.01 rad) from q_s = [-pi/4, 3pi/4] to
  q_g = [5pi/8, -pi/2] among two discs and two boxes in its plane (the figure's obstacles are lost;
  these are rc2_planning.motion_problems.fig_s12_3_obstacles(), here as simulator spheres and boxes
  cut by the plane y = 0). The small disc next to the base stops link 1, so the path turns joint 1
  the other way round, through +-pi. The shortcut path is timed with rest-to-rest quintics at the
  minimum durations of 10 rad/s and 20 rad/s^2, and computed torque (002 eq. (87)) tracks it.
  Plots: rc2_bringup.plots_planning.
robot: planar_2r
duration: 2.0
record: [/joint_states, /joint_trajectory, /plan, /planner/cspace_path, /ground_truth/external_wrench, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [-0.7853981633974483, 2.356194490192345]
      viscous_friction: [0.0, 0.0]
      obstacles: [disc, small, left, top]
      obstacle: &obstacles
        disc: {shape: sphere, position: [1.3, 0.0, 0.5], radius: 0.2}
        small: {shape: sphere, position: [0.5, 0.0, 0.2], radius: 0.1}
        left: {shape: box, position: [-1.2, 0.0, -0.5], size: [0.3, 0.2, 0.5]}
        top: {shape: box, position: [0.9, 0.0, 1.35], size: [0.5, 0.2, 0.3]}
    required: true
  - module: rc2_planning.nodes.motion_planner_node
    name: motion_planner
    parameters:
      planner: prm
      seed: 0
      samples: 200
      max_neighbours: 10
      max_distance: 1.5
      check_step: 0.01
      clearance: 0.03
      timing_law: quintic
      acceleration_limit: [20.0]
      sample_period_s: 0.001
      obstacles: [disc, small, left, top]
      obstacle: *obstacles
      start: {position: [-0.7853981633974483, 2.356194490192345]}
      goal: {position: [1.9634954084936207, -1.5707963267948966]}
    required: true
  - module: controller
    name: controller
    parameters:
      law: computed_torque
      wait_for_trajectory: true
      gains: {kp: [400.0, 400.0], kd: [40.0, 40.0]}
    required: true
