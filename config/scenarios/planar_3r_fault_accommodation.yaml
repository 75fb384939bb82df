description: >-
  Fault accommodation (002 §20) on the redundant planar_3r, velocity-commanded: the tip runs a circle of
  0.15 m in 4 s (kinematic_fault_tolerant, K = 20). At 1 s the actuator of joint2 fails totally
  (fault.*: the joint no longer follows its command, it stays locked); 50 ms later the fault is known
  (gains.isolation_time_s) and the controller takes joint2 out of the Jacobian: joint1 and joint3 carry the
  2-D task alone. Override controller.law with kinematic_cartesian to see the plain law lag behind.
robot: planar_3r
duration: 4.0
record: [/joint_states, /joint_commands, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      command_mode: velocity
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.3, 1.0, 0.8]
      fault: {joint: joint2, type: total, start_s: 1.0}
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_fault_tolerant
      gains:
        path: circle
        center: [0.20899461, 1.06114388]
        radius: 0.15
        duration: 4.0
        turns: 1.0
        phase: 0.0
        kp: [20.0]
        inverse: inverse
        faulty_joint: 1
        isolation_time_s: 1.05
    required: true
