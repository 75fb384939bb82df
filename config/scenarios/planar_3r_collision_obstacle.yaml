description: >-
  planar_3r swings fast about joint 1 towards a set-point through free space and strikes a box placed in
  the simulator (a pybullet contact, not an injected force) with link 3. The collision detector
  signals it and isolates link 3; the controller reacts by floating (gravity compensation only).
robot: planar_3r
duration: 1.5
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /collision/wrench,
         /ground_truth/external_wrench, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      lockstep_peers: [collision/residual]   # the detector is a lockstep participant: no sample lost or trailing
      initial_position: [-0.6, 0.0, 0.0]
      obstacles: [box]
      # 1.3 m from the base at 0.3 rad: only link 3 (1.0-1.5 m from the base when straight) reaches it
      obstacle: {box: {shape: box, position: [1.2419, 0.0, 0.3842], size: [0.1, 0.3, 0.1]}}
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      gains: {kp: [60.0, 40.0, 20.0], kd: [15.0, 8.0, 3.0]}
      setpoint: {position: [0.8, 0.0, 0.0]}
      reaction: float
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0], latch: true}
    required: true
