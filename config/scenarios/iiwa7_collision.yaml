description: >-
  iiwa7 held at a bent posture by PD + gravity (no gains given: the controller derives them from the
  believed inertia at q0, Kp_i = w^2 M_ii(q0), Kd_i = 2 zeta w M_ii(q0), w = 20 rad/s, zeta = 1); from t = 0.5 s to 1.0 s the
  simulator pushes link 5 with 18 N along its x axis and 12 N along its z axis at the point
  (0, 0.05, 0.1) of the link (rotating with it). The momentum residual (002 §20, K_I = 200 1/s)
  detects it, isolates link 5 (joints 6 and 7 feel nothing) and identifies the force at the known
  contact point, F = pinv(J_c^T) r (002 §20.3.3).
robot: iiwa7
duration: 1.2
record: [/joint_states, /joint_commands, /collision/residual, /collision/detected, /collision/wrench,
         /ground_truth/external_wrench, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      lockstep_peers: [collision/residual]   # the detector is a lockstep participant: no sample lost or trailing
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
      lockstep_timeout_s: 20.0   # wall; a loaded machine must not turn into a different experiment
      disturbance: {link: lbr_iiwa_link_5, force: [18.0, 0.0, 12.0], point: [0.0, 0.05, 0.1], frame: link,
                    start_s: 0.5, end_s: 1.0}
    required: true
  - module: controller
    name: controller
    parameters:
      law: pd_gravity
      setpoint: {position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]}
    required: true
  - module: collision_detector
    name: collision_detector
    parameters:
      gain: [200.0]
      thresholds: [0.2]
      latch: false
      contact_frames: [lbr_iiwa_link_1, lbr_iiwa_link_2, lbr_iiwa_link_3, lbr_iiwa_link_4, lbr_iiwa_link_5,
                       lbr_iiwa_link_6, lbr_iiwa_link_7]
      contact_points: [0.0, 0.0, 0.0,  0.0, 0.0, 0.0,  0.0, 0.0, 0.0,  0.0, 0.0, 0.0,  0.0, 0.05, 0.1,
                       0.0, 0.0, 0.0,  0.0, 0.0, 0.0]
    required: true
