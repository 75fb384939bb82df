description: >-
  rp_planar moves to a set-point in its vertical plane; from t = 2 s to 3 s the simulator pushes the tip
  with 20 N perpendicular to link 2 (rotating with it). The momentum residual (002 §20) sees
  tau_ext = J_tip^T F = (q2 * 20 N, 0): the prismatic joint feels nothing, so the force is detected but
  isolated to link 1 (002 §20.3.3, "detected with wrong isolation").
robot: rp_planar
duration: 4.0
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /collision/wrench,
         /ground_truth/external_wrench, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      initial_position: [0.3, 0.8]
      disturbance: {link: link2, force: [0.0, 0.0, 20.0], point: [0.0, 0.0, 0.0], frame: link,
                    start_s: 2.0, end_s: 3.0}
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      gains: {kp: [100.0, 100.0], kd: [20.0, 20.0]}
      setpoint: {position: [0.6, 1.0]}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters: {gain: [100.0], thresholds: [1.0, 1.0], latch: false}
    required: true
