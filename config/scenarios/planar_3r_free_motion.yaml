description: >-
  planar_3r makes a fast collision-free motion (a cubic spline through waypoints 0.6 s apart, joint
  speeds of several rad/s) under inverse-dynamics feed-forward + PD, with the collision detector at
  1 N m thresholds and the exact model: no detection may occur. A second detector believes 5 % more
  mass (model.mass_scale 1.05) with thresholds calibrated for that error (from `rc2 bench collision`:
  1.5 x max|r| over the first 30 s of its 60 s multi-sine run, at least 1 N m) and must not detect
  either. Bag-backed false-alarm test; the 60 s figures are `rc2 bench collision`.
robot: planar_3r
duration: 3.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /diagnostics,
         /collision_mass_error/residual, /collision_mass_error/detected]
nodes:
  - module: sim
    name: sim
    parameters:
      # both detectors are lockstep participants: no sample lost or trailing
      lockstep_peers: [collision/residual, collision_mass_error/residual]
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
  - module: collision_detector
    name: collision_detector_mass_error
    parameters:
      gain: [100.0]
      thresholds: [5.62, 2.92, 1.0]   # calibrated with the 5 % mass error (see the description)
      latch: true
      model: {mass_scale: [1.05]}
    remaps: {/collision/residual: /collision_mass_error/residual, /collision/detected: /collision_mass_error/detected,
             /collision/wrench: /collision_mass_error/wrench}
    required: true
