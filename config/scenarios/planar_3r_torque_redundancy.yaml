description: |
  planar_3r tracking a circle with torque-level redundancy resolution (002 §3, eqs. (21)-(25)): the
  acceleration-level LQ law torque_lq (min ½ (q̈ − q̈₀)ᵀ M (q̈ − q̈₀) subject to J q̈ = ẍ_c, q̈₀ = −K_null q̇)
  moves the tip (2-D task, 3 joints) on a 0.2 m circle in 2 s. Override controller.law with
  torque_min_norm, torque_min_norm_minv2 or torque_min_norm_minv for the three torque norms (their
  self-motion is undamped: over long runs the plain norm builds up torque, see docs/course.md).
robot: planar_3r
duration: 2.5
record: [/joint_states, /joint_commands, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.3, 1.0, 0.8]
      viscous_friction: [0.0, 0.0, 0.0]
    required: true
  - module: controller
    name: controller
    parameters:
      law: torque_lq
      gains: {kp: [100.0], kd: [20.0], kd_null: 5.0}
      setpoint: {pose: [0.35899461, 0.0, 1.06114388]}
      circle: {center: [0.15899461, 0.0, 1.06114388], radius: 0.2, period_s: 2.0}
    required: true
