description: >-
  Fault accommodation (002 §20) driven by run-time isolation, torque mode: planar_3r tracks a 0.2 m tip
  circle in 2 s (torque_fault_tolerant, torque_lq before the fault). At 0.5 s the actuator of joint3 fails
  totally (fault.*: no torque, the joint floats). The collision_detector runs on the COMMANDED torque, so
  the fault is a residual r_3 ~ -u_cmd,3 (002 eq. (174)): it detects and isolates joint3 and publishes
  /collision/isolated_joint; the controller (accommodation_source: detector) calls accommodate(2) from
  the next state it answers and solves the task with tau_3 = 0. Override controller.accommodation_source
  with time (gains.faulty_joint -1: torque_lq throughout) to see the task lost without accommodation.
robot: planar_3r
duration: 2.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /collision/isolated_joint,
         /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      lockstep_peers: [collision/residual]   # the detector answers every state before the sim steps
      initial_position: [0.3, 1.0, 0.8]
      viscous_friction: [0.0, 0.0, 0.0]
      fault: {joint: joint3, type: total, start_s: 0.5}
    required: true
  - module: controller
    name: controller
    parameters:
      law: torque_fault_tolerant
      accommodation_source: detector
      gains: {kp: [100.0], kd: [20.0], kd_null: 5.0}
      setpoint: {pose: [0.35899461, 0.0, 1.06114388]}
      circle: {center: [0.15899461, 0.0, 1.06114388], radius: 0.2, period_s: 2.0}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0], torque_source: commanded, latch: true}
    required: true
