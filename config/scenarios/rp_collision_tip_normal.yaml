description: >-
  rp_planar follows a cubic-spline trajectory through three waypoints in its vertical plane
  (planner -> inverse-dynamics feed-forward + PD); from t = 2 s to 3 s the simulator pushes the tip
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
      lockstep_peers: [collision/residual]   # the detector is a lockstep participant: no sample lost or trailing
      initial_position: [0.3, 0.8]
      lockstep_timeout_s: 20.0   # wall; a loaded machine must not turn into a different experiment
      disturbance: {link: link2, force: [0.0, 0.0, 20.0], point: [0.0, 0.0, 0.0], frame: link,
                    start_s: 2.0, end_s: 3.0}
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      timing_law: spline
      start.position: [0.3, 0.8]
      waypoints.positions: [0.7, 1.1,  1.0, 0.9,  0.5, 0.7]   # k x n flattened [rad, m]
      waypoints.times: [1.5, 3.0, 4.0]
      sample_period_s: 0.001
    required: true
  - module: controller
    name: controller
    parameters:
      law: feedforward_pd
      wait_for_trajectory: true
      gains: {kp: [400.0, 400.0], kd: [40.0, 40.0]}
    required: true
  - module: collision_detector
    name: collision_detector
    # the contact is known to be at the tip: identify F = pinv(J_tip^T) r whichever link is isolated
    parameters: {gain: [100.0], thresholds: [1.0, 1.0], latch: false, contact_frames: [tip, tip]}
    required: true
