description: >-
  planar_3r makes a fast collision-free motion (peak joint speed about 10 rad/s) under PD + gravity
  to a distant set-point, with the collision detector at 1 N m thresholds and the exact model: no
  detection may occur. Bag-backed false-alarm test; the 60 s figure is `rc2 bench collision`.
robot: planar_3r
duration: 3.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      initial_position: [-1.0, 1.2, -1.0]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      gains: {kp: [60.0, 30.0, 10.0], kd: [15.0, 6.0, 1.5]}
      setpoint: {position: [0.8, -0.6, 1.0]}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0], latch: true}
    required: true
