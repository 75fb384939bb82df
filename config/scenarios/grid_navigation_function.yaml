description: >-
  003 Fig. S12.7: navigation function on an occupancy grid. map_publisher latches a 7 x 7 grid of
  0.5 m cells (two walls and a block: rc2_planning.navfn.fig_s12_7_grid(), the figure's grid is lost)
  on /map; two motion_planner instances in base mode build the wavefront from the goal cell (7, 7)
  (1-based, centre (3.25, 3.25) m) and descend it from cell (1, 1) (centre (0.25, 0.25) m): /plan with
  2-adjacency (14 moves), /plan_adjacency_1 with 1-adjacency (20 moves). The diffdrive stands at the
  start cell (no goal for its controller): this is a planning demonstration for a point robot (a
  2-adjacency step passes the corner of an occupied cell; docs/motion_planning.md). Plot:
  python -m rc2_bringup.plots_planning BAG OUT --planner grid.
robot: diffdrive
duration: 0.5
record: [/map, /plan, /plan_adjacency_1, /ground_truth/odom, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 100.0
      mobile: {initial_pose: [0.25, 0.25, 0.0]}
    required: true
  - module: rc2_planning.nodes.map_publisher_node
    name: map_publisher
    parameters:
      resolution: 0.5
      origin: [0.0, 0.0]
      rows: [".......", "#####..", "..#....", ".......", "..#####", ".......", "......."]
    required: true
  - module: rc2_planning.nodes.motion_planner_node
    name: motion_planner
    joint_states_subscriber: true   # start_gate: the sim starts once the plan is out
    parameters: &navfn
      mode: base
      base_planner: navigation_function
      adjacency: 2
      start_gate: true
      start: {position: [0.25, 0.25]}
      goal: {position: [3.25, 3.25]}
    required: true
  - module: rc2_planning.nodes.motion_planner_node
    name: motion_planner_adjacency_1
    joint_states_subscriber: true
    remaps: {plan: plan_adjacency_1}
    parameters:
      <<: *navfn
      adjacency: 1
    required: true
  - module: rc2_control.nodes.mobile_controller_node
    name: mobile_controller
    remaps: {odom: ground_truth/odom}
    parameters:
      law: posture_regulation
    required: true
