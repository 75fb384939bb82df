description: >-
  planar_2r moves to and holds a set-point; from t = 1.5 s actuator 2 adds a 5 N m bias (002 eq. (174)).
  The collision detector runs on the COMMANDED torque (torque_source: commanded), so the fault shows up
  in residual 2 only (r ~ u_applied - u_cmd) and is isolated to joint 2.
robot: planar_2r
duration: 3.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      lockstep_peers: [collision/residual]   # the detector is a lockstep participant: no sample lost or trailing
      initial_position: [0.0, 0.0]
      fault: {joint: joint2, type: bias, start_s: 1.5, value: 5.0}
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      gains: {kp: [100.0, 100.0], kd: [20.0, 20.0]}
      setpoint: {position: [0.5, 0.8]}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0], torque_source: commanded, latch: true}
    required: true
