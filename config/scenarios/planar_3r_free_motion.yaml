description: >-
  planar_3r makes a fast collision-free motion (a cubic spline through waypoints 0.6 s apart, joint
  speeds of several rad/s) under inverse-dynamics feed-forward + PD, with the collision detector at
  1 N m thresholds and the exact model: no detection may occur. Bag-backed false-alarm test; the
  60 s figures are `rc2 bench collision`.
robot: planar_3r
duration: 3.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      lockstep_peers: [/collision/residual]   # the detector is a lockstep participant: no sample lost or trailing
      initial_position: [-1.0, 1.2, -1.0]
      lockstep_timeout_s: 20.0   # wall; a loaded machine must not turn into a different experiment
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: spline
      start.position: [-1.0, 1.2, -1.0]
      waypoints.positions: [0.4, -0.8, 1.0,  -1.0, 1.0, -1.2,  0.6, -0.9, 1.1,  -0.5, 0.8, -0.6,  0.0, 0.0, 0.0]
      waypoints.times: [0.6, 1.2, 1.8, 2.4, 3.0]
      sample_period_s: 0.001
    required: true
  - module: controller
    name: controller
    parameters:
      law: feedforward_pd
      wait_for_trajectory: true
      gains: {kp: [400.0, 400.0, 400.0], kd: [40.0, 40.0, 40.0]}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0], latch: true}
    required: true
