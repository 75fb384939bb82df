# Course atlas: every course item (seed file + equation, section, problem or task) with the code that
# implements it, the test that checks it and, where one exists, the scenario that runs it on a robot.
# Read by `rc2 course` (rc2_bringup/course_cli.py); tests/unit/test_course_atlas.py checks that every
# `code` is an importable dotted path and every `test` an existing test function.
#
# Schema (one mapping per entry; add entries anywhere, `rc2 course` sorts them):
#   item:     "002 eq. (87)" | "002 eqs. (26)-(27)" | "002 §5.9.2" | "003 Problem 3.22" | "001 Task 1.1"
#   title:    one line saying what it is
#   code:     dotted path of a module, class, function or method (rc2_control.laws.tracking.ComputedTorque)
#   test:     tests/PATH.py::test_function
#   scenario: config/scenarios/NAME.yaml (optional)
entries:
- item: 001 eq. (29)
  title: 'Course planar pose (x, y, phi) (3,) of ``frame`` (default: the end effector) from the URDF.'
  code: rc2_control.kinematics.planar_pose
  test: tests/unit/test_kinematics.py::test_urdf_planar_pose_and_jacobians_match_dh
- item: 001 eq. (30)
  title: q̇ = K(J) (ẋ_d + K_p (x_d − x)) for the tip position in the arm's plane.
  code: rc2_control.laws.kinematic.KinematicCartesian
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_2r_001_task_p_control.yaml
- item: 001 eq. (31)
  title: Analytic planar Jacobian (3 x n) of (x, y, phi) from the URDF; first two rows are 001 eq. (31).
  code: rc2_control.kinematics.planar_jacobian
  test: tests/unit/test_kinematics.py::test_urdf_planar_pose_and_jacobians_match_dh
- item: 001 Task 1.1
  title: A Denavit-Hartenberg table (one row per link/frame).
  code: rc2_control.kinematics.DHTable
  test: tests/unit/test_kinematics.py::test_planar_dh_matches_closed_form_001_eq29
- item: 001 Task 1.1
  title: 'The modified DH table of 001 Task 1.1 (Fig. 2): rows 1, 2 revolute and the fixed row E.'
  code: rc2_control.kinematics.planar_2r_modified_dh
  test: tests/unit/test_kinematics.py::test_planar_dh_matches_closed_form_001_eq29
- item: 002 eqs. (1)-(3), (6)-(7)
  title: Φ(psi, q) = ∂p/∂psi of the last frame's origin (len(coords) x 4 n_rows) at configuration q.
  code: rc2_control.calibration.position_regressor
  test: tests/unit/test_calibration.py::test_regressor_matches_finite_differences
- item: 002 eq. (2)
  title: Stacked parameter vector psi = [alpha; a; d; theta] (4 n_rows,), 002 eq. (2).
  code: rc2_control.kinematics.DHTable.parameters
  test: tests/unit/test_calibration.py::test_non_identifiable_set_fits_data_with_minimum_norm_correction
- item: 002 eq. (9)
  title: One closed-loop inverse kinematics velocity q̇ (n,).
  code: rc2_control.kinematics.clik_velocity
  test: tests/unit/test_kinematics.py::test_solve_ik_pinv_dls_transpose_converge_on_redundant_arm
- item: 002 eq. (9)
  title: Moore-Penrose pseudo-inverse J^# (n x m) by SVD with a rank tolerance.
  code: rc2_control.redundancy.pinv
  test: tests/unit/test_redundancy.py::test_pinv_full_rank_closed_form
- item: 002 eq. (10)
  title: Weighted pseudo-inverse J_W^# = W^{-1} J^T (J W^{-1} J^T)^{-1} (n x m), W symmetric positive definit
  code: rc2_control.redundancy.weighted_pinv
  test: tests/unit/test_redundancy.py::test_weighted_pinv_closed_form_and_minimum_weighted_norm
- item: 002 eq. (11)
  title: One closed-loop inverse kinematics velocity q̇ (n,).
  code: rc2_control.kinematics.clik_velocity
  test: tests/unit/test_kinematics.py::test_solve_ik_pinv_dls_transpose_converge_on_redundant_arm
- item: 002 eq. (11)
  title: q̇ = K(J) (ẋ_d + K_p (x_d − x)) for the tip position in the arm's plane.
  code: rc2_control.laws.kinematic.KinematicCartesian
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_2r_001_task_p_control.yaml
- item: 002 eq. (11)
  title: Damped least-squares inverse J^T (J J^T + mu² I)^{-1} (n x m).
  code: rc2_control.redundancy.dls_pinv
  test: tests/unit/test_redundancy.py::test_dls_closed_form_and_least_squares_property
- item: 002 eq. (12)
  title: Orthogonal projector I − J^# J (n x n) on the null space of J (002 eq. (12)).
  code: rc2_control.redundancy.null_space_projector
  test: tests/unit/test_redundancy.py::test_null_space_motion_does_not_move_the_task
- item: 002 eqs. (12)-(15), (24)-(25)
  title: 'q̇ = J^# ṙ + (I − J^# J) q̇_0 (n,): the task plus the preferred velocity q̇_0 projected in the null '
  code: rc2_control.redundancy.projected_gradient
  test: tests/unit/test_redundancy.py::test_projected_gradient_minimises_distance_from_preferred_velocity
- item: 002 eqs. (13), (22)-(25)
  title: 'q̇ = J^# ṙ + (I − J^# J) q̇_0 (n,): the task plus the preferred velocity q̇_0 projected in the null '
  code: rc2_control.redundancy.projected_gradient
  test: tests/unit/test_redundancy.py::test_projected_gradient_minimises_distance_from_preferred_velocity
- item: 002 eq. (15)
  title: q̇ = K(J) (ẋ_d + K_p (x_d − x)) for the tip position in the arm's plane.
  code: rc2_control.laws.kinematic.KinematicCartesian
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_2r_001_task_p_control.yaml
- item: 002 eq. (16)
  title: Reduced-gradient solution (n,) that climbs H while executing the task exactly.
  code: rc2_control.redundancy.reduced_gradient
  test: tests/unit/test_redundancy.py::test_reduced_gradient_executes_task_and_matches_minor_choice
- item: 002 eq. (17)
  title: 'q̈ = J^# (r̈ − J̇ q̇) + (I − J^# J) q̈_0 (n,): minimum-norm ||q̈ − q̈_0|| joint acceleration.'
  code: rc2_control.redundancy.acceleration_resolution
  test: tests/unit/test_redundancy.py::test_acceleration_resolution_and_null_space_damping
- item: 002 eqs. (18)-(19)
  title: 'Two-task priority solution (n,): task 1 exactly, task 2 as well as possible in N(J1).'
  code: rc2_control.redundancy.task_priority_two
  test: tests/unit/test_redundancy.py::test_task_priority_two_equals_recursive
- item: 002 eq. (19)
  title: 'Two-task priority solution (n,): task 1 exactly, task 2 as well as possible in N(J1).'
  code: rc2_control.redundancy.task_priority_two
  test: tests/unit/test_redundancy.py::test_task_priority_two_equals_recursive
- item: 002 eq. (20)
  title: 'Tip path under hard joint velocity bounds: SNS with time scaling of the path.'
  code: rc2_control.laws.kinematic.KinematicSns
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_3r_sns.yaml
- item: 002 eq. (21)
  title: 'The task constraint on the torque: A τ = b with A = J M⁻¹, b = ẍ + J M⁻¹ n.'
  code: rc2_control.torque_redundancy.torque_constraint
  test: tests/unit/test_torque_redundancy.py::test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares
- item: 002 eqs. (21)-(25)
  title: Torque-level LQ redundancy law on planar_3r through the nodes (a circle)
  code: rc2_control.laws.torque_redundancy.TorqueLq
  test: tests/integration/test_torque_redundancy_scenario.py::test_torque_lq_tracks_the_circle_with_bounded_self_motion
  scenario: config/scenarios/planar_3r_torque_redundancy.yaml
- item: 002 eqs. (26)-(27)
  title: Acceleration-level redundancy resolution by the slack QP of 002 eqs. (26)-(27) (module docstring).
  code: rc2_control.qp_redundancy.qp_acceleration
  test: tests/unit/test_qp_redundancy.py::test_unconstrained_qp_is_the_damped_least_squares_closed_form
- item: 002 eq. (31)
  title: Joint torques tau = M qdd + C qd + g (recursive Newton-Euler, no friction).
  code: rc2_control.model.RobotModel.inverse_dynamics
  test: tests/unit/test_model.py::test_inverse_dynamics_is_m_qdd_plus_c_qd_plus_g
- item: 002 eq. (31)
  title: 'The task constraint on the torque: A τ = b with A = J M⁻¹, b = ẍ + J M⁻¹ n.'
  code: rc2_control.torque_redundancy.torque_constraint
  test: tests/unit/test_torque_redundancy.py::test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares
- item: 002 eqs. (31)-(32)
  title: Joint-space inertia matrix M(q), symmetric positive definite.
  code: rc2_control.model.RobotModel.inertia
  test: tests/unit/test_model.py::test_inertia_symmetric_positive_definite
- item: 002 eq. (33)
  title: Inertia of a homogeneous parallelepiped about its centre of mass, in its principal axes.
  code: rc2_control.dynamics_extras.box_inertia
  test: tests/unit/test_dynamics_extras.py::test_box_inertia_eq_33_against_numerical_integration
- item: 002 eq. (34)
  title: Inertia of a homogeneous hollow cylinder about its centre of mass, axis along x.
  code: rc2_control.dynamics_extras.hollow_cylinder_inertia
  test: tests/unit/test_dynamics_extras.py::test_hollow_cylinder_inertia_eq_34_against_numerical_integration
- item: 002 eqs. (35)-(36)
  title: 'Coriolis/centrifugal matrix C(q, qd) (Christoffel symbols): Mdot - 2C is skew-symmetric.'
  code: rc2_control.model.RobotModel.coriolis
  test: tests/unit/test_model.py::test_coriolis_is_the_christoffel_matrix
- item: 002 eq. (36)
  title: A non-standard S′ = S + α (u vᵀ − v uᵀ) with S′ q̇ = c(q, q̇) and Ṁ − 2S′ skew-symmetric.
  code: rc2_control.dynamics_extras.skew_preserving_factorisation
  test: tests/unit/test_dynamics_extras.py::test_non_standard_factorisations_s_prime_and_s_second
- item: 002 eq. (38)
  title: Kinetic energy T = 1/2 qd^T M(q) qd [J] (002 eq. (38)).
  code: rc2_control.model.RobotModel.kinetic_energy
  test: tests/unit/test_dynamics_extras.py::test_moving_frames_kinetic_energy_equals_the_model
- item: 002 eqs. (41), (43)
  title: Gravitational potential energy U(q) = -sum m_i g0^T p_ci [J] (zero at world z = 0), 002 eqs. (41), (
  code: rc2_control.model.RobotModel.potential_energy
  test: tests/unit/test_model.py::test_energy_and_momentum
- item: 002 eqs. (41)-(44)
  title: Coefficients a_k of U = g0 Σ_k a_k sin θ_k for a planar nR arm in a vertical plane.
  code: rc2_control.dynamics_extras.planar_gravity_coefficients
  test: tests/unit/test_dynamics_extras.py::test_planar_gravity_closed_form_matches_the_model
- item: 002 eq. (44)
  title: Coefficients a_k of U = g0 Σ_k a_k sin θ_k for a planar nR arm in a vertical plane.
  code: rc2_control.dynamics_extras.planar_gravity_coefficients
  test: tests/unit/test_dynamics_extras.py::test_planar_gravity_closed_form_matches_the_model
- item: 002 eq. (44)
  title: Gravity torque g(q) = dU/dq (the torque that holds the robot still), 002 eq. (44).
  code: rc2_control.model.RobotModel.gravity
  test: tests/unit/test_dynamics_extras.py::test_planar_gravity_closed_form_matches_the_model
- item: 002 eqs. (50)-(52)
  title: Joint-torque regressor Y(q, qd, qdd) with Y @ parameters() == inverse_dynamics(q, qd, qdd).
  code: rc2_control.model.RobotModel.regressor
  test: tests/unit/test_model.py::test_regressor_times_parameters_is_inverse_dynamics
- item: 002 eqs. (69)-(70)
  title: 'u = Kp (q_d - q) - Kd qd + g(q), 002 eq. (93): PD with on-line gravity cancellation.'
  code: rc2_control.laws.regulation.PdGravity
  test: tests/unit/test_laws.py::test_pd_gravity_lyapunov_function_is_non_increasing
  scenario: config/scenarios/planar_2r_actuator_fault.yaml
- item: 002 eq. (71)
  title: u = M̂(q) qdd_d + Ŝ(q, qd) qd_d + ĝ(q) + F̂_v qd_d + Kp e + Kd ė, 002 eq. (91).
  code: rc2_control.laws.tracking.Passivity
  test: tests/unit/test_laws.py::test_tracking_laws_converge_on_the_exact_model
- item: 002 eq. (75)
  title: u = Kp (q_d - q) - Kd qd, 002 eq. (75); globally asymptotically stable without gravity (Th. 1).
  code: rc2_control.laws.regulation.Pd
  test: tests/unit/test_laws.py::test_pd_without_gravity_settles_where_kp_e_equals_g
  scenario: config/scenarios/planar_2r_pd_no_gravity.yaml
- item: 002 eq. (76)
  title: Estimate α = max_q ||∂g/∂q||₂ (002 eq. (76)) by central differences on random configurations.
  code: rc2_control.laws.regulation.gravity_gradient_bound
  test: tests/unit/test_laws.py::test_gravity_gradient_bound_matches_closed_form_for_planar_2r
- item: 002 eq. (78)
  title: u = Kp (q_d - q) - Kd qd + ĝ(q_d), 002 eq. (78); GAS if λ_min(Kp) > α (Th. 2, eq. (76)).
  code: rc2_control.laws.regulation.PdGravitySetpoint
  test: tests/unit/test_laws.py::test_pd_gravity_setpoint_converges_when_kp_exceeds_alpha
- item: 002 eq. (79)
  title: 'u = ĝ(q): the believed model''s gravity torque (001 Task 1; 002 eq. (79) with Kp = Kd = 0).'
  code: rc2_control.laws.regulation.GravityCompensation
  test: tests/unit/test_laws.py::test_gravity_compensation_keeps_the_arm_still
  scenario: config/scenarios/planar_2r_gravity_compensation.yaml
- item: 002 eq. (79)
  title: u = Kp (q_d - q) - Kd qd + ĝ(q), 002 eq. (79), ĝ from the believed (approximate) model.
  code: rc2_control.laws.regulation.PdGravityApprox
  test: tests/unit/test_laws.py::test_pd_gravity_approx_settles_where_kp_e_equals_the_gravity_estimate_error
- item: 002 eq. (80)
  title: u = Kp e - Kd qd + Ki ∫ e dt, 002 eq. (80), with anti-windup.
  code: rc2_control.laws.regulation.Pid
  test: tests/unit/test_laws.py::test_pid_anti_windup_bounds_the_integral
  scenario: config/scenarios/planar_2r_pid.yaml
- item: 002 eq. (81)
  title: u = Kp e - Kd qd + Ki ∫ tanh(e) dt, 002 eq. (81) (saturated integral action).
  code: rc2_control.laws.regulation.PidSaturated
  test: tests/unit/test_laws.py::test_heavy_believed_model_demands_torque_beyond_the_effort_limit
- item: 002 eq. (82)
  title: u_i = γ Kp (q_d - q) - Kd qd + u_{i-1}, 002 eq. (82); u_0 = 0.
  code: rc2_control.laws.regulation.IlcGravity
  test: tests/unit/test_laws.py::test_ilc_converges_with_theorem_3_gains
  scenario: config/scenarios/planar_2r_ilc_gravity.yaml
- item: 002 eq. (83)
  title: u_i = γ Kp (q_d - q) - Kd qd + u_{i-1}, 002 eq. (82); u_0 = 0.
  code: rc2_control.laws.regulation.IlcGravity
  test: tests/unit/test_laws.py::test_ilc_converges_with_theorem_3_gains
  scenario: config/scenarios/planar_2r_ilc_gravity.yaml
- item: 002 eq. (85)
  title: u = û_d + Kp e + Kd ė, 002 eq. (85) (inverse-dynamics feed-forward + PD).
  code: rc2_control.laws.tracking.FeedforwardPd
  test: tests/unit/test_laws.py::test_tracking_laws_converge_on_the_exact_model
  scenario: config/scenarios/pendulum_min_time_swing_up.yaml
- item: 002 eq. (86)
  title: u = û_d + M̂(q_d) [Kp e + Kd ė] (PD scaled by the inertia along the path)
  code: rc2_control.laws.tracking.FeedforwardVariablePd
  test: tests/unit/test_laws.py::test_tracking_laws_converge_on_the_exact_model
- item: 002 eq. (87)
  title: u = M̂(q) [qdd_d + Kp e + Kd ė] + n̂(q, qd), 002 eq. (87) (feedback linearisation).
  code: rc2_control.laws.tracking.ComputedTorque
  test: tests/unit/test_laws.py::test_computed_torque_error_follows_the_linear_second_order_solution
  scenario: config/scenarios/planar_2r_computed_torque.yaml
- item: 002 eq. (88)
  title: Computed torque with integral action
  code: rc2_control.laws.tracking.ComputedTorquePid
  test: tests/unit/test_laws.py::test_tracking_laws_converge_on_the_exact_model
- item: 002 eqs. (89)-(90), (109)
  title: u = M̂(q) [qdd_d + Kp e + Kd ė] + n̂(q, qd), 002 eq. (87) (feedback linearisation).
  code: rc2_control.laws.tracking.ComputedTorque
  test: tests/unit/test_laws.py::test_computed_torque_error_follows_the_linear_second_order_solution
  scenario: config/scenarios/planar_2r_computed_torque.yaml
- item: 002 eq. (91)
  title: u = M̂(q) qdd_d + Ŝ(q, qd) qd_d + ĝ(q) + F̂_v qd_d + Kp e + Kd ė, 002 eq. (91).
  code: rc2_control.laws.tracking.Passivity
  test: tests/unit/test_laws.py::test_tracking_laws_converge_on_the_exact_model
- item: 002 eq. (93)
  title: 'u = Kp (q_d - q) - Kd qd + g(q), 002 eq. (93): PD with on-line gravity cancellation.'
  code: rc2_control.laws.regulation.PdGravity
  test: tests/unit/test_laws.py::test_pd_gravity_lyapunov_function_is_non_increasing
  scenario: config/scenarios/planar_2r_actuator_fault.yaml
- item: 002 eq. (94)
  title: Trial-to-trial error prediction e_{k+1} = (β − α W) e_k of the learning update
  code: rc2_control.laws.learning.predict_next_error
  test: tests/unit/test_learning_laws.py::test_repetitive_learning_error_shrinks_trial_by_trial_as_predicted
- item: 002 eqs. (94)-(99)
  title: Repetitive learning control, 002 eqs. (94)-(99) (see module docstring).
  code: rc2_control.laws.learning.RepetitiveLearning
  test: tests/unit/test_learning_laws.py::test_repetitive_learning_error_shrinks_trial_by_trial_as_predicted
- item: 002 eq. (95)
  title: Contraction condition ‖β − α W‖ < 1 of repetitive learning, checked before the first trial
  code: rc2_control.laws.learning.contraction_factor
  test: tests/unit/test_learning_laws.py::test_learning_filter_and_contraction_closed_forms
- item: 002 eq. (98)
  title: 'W_i(jω) of 002 eq. (98) per joint: (n, len(ω)) complex.'
  code: rc2_control.laws.learning.learning_filter
  test: tests/unit/test_learning_laws.py::test_learning_filter_and_contraction_closed_forms
- item: 002 eqs. (100)-(105)
  title: Robust control against the perturbation δ of feedback linearisation
  code: rc2_control.laws.robust
  test: tests/unit/test_laws.py::test_robust_law_beats_computed_torque_with_20_percent_mass_error
- item: 002 eqs. (100)-(107)
  title: Approximate feedback linearisation with a Gaussian-process correction (scikit-learn)
  code: rc2_control.laws.learned.GpFeedbackLinearisation
  test: tests/unit/test_gp_feedback_linearisation.py::test_gp_correction_reduces_the_tracking_error_under_a_20_percent_mass_error
- item: 002 eq. (105)
  title: Perturbation δ of approximate feedback linearisation from the two models
  code: rc2_control.laws.learned.perturbation_model
  test: tests/unit/test_gp_feedback_linearisation.py::test_gp_correction_reduces_the_tracking_error_under_a_20_percent_mass_error
- item: 002 eq. (106)
  title: τ = M̂ (u + ε) + n̂, ε = −μ_GP(q, q̇, u) once :meth:`fit` has been called (ε = 0 before), 002 eq. (1
  code: rc2_control.laws.learned.GpFeedbackLinearisation
  test: tests/unit/test_gp_feedback_linearisation.py::test_gp_correction_reduces_the_tracking_error_under_a_20_percent_mass_error
- item: 002 eqs. (110)-(111)
  title: Slotine-Li adaptive tracking law (payload or all parameters)
  code: rc2_control.laws.adaptive.Adaptive
  test: tests/unit/test_laws.py::test_adaptive_estimates_an_unknown_tip_payload
  scenario: config/scenarios/planar_2r_adaptive_payload.yaml
- item: 002 eq. (115)
  title: Gravity coefficients g(q) = G(q) a_g (independent columns of Y(q, 0, 0))
  code: rc2_control.laws.adaptive_gravity.gravity_basis
  test: tests/unit/test_learning_laws.py::test_adaptive_gravity_regulation_recovers_g_at_the_goal_not_a_g
- item: 002 eqs. (116)-(117)
  title: u = G(q) â_g + K_P e − K_D q̇, â̇_g = γ Gᵀ (2e / (1 + 2‖e‖²) − β q̇), 002 eqs. (116)-(117).
  code: rc2_control.laws.adaptive_gravity.AdaptiveGravity
  test: tests/unit/test_learning_laws.py::test_adaptive_gravity_regulation_recovers_g_at_the_goal_not_a_g
- item: 002 eq. (118)
  title: u = Jᵀ(q) Kp (p_d - p) - Kd qd + ĝ(q), 002 eq. (118) (Th. 5).
  code: rc2_control.laws.cartesian.CartesianPd
  test: tests/node/test_controller_node.py::test_cartesian_law_publishes_ee_pose_and_uses_pose_setpoint
  scenario: config/scenarios/planar_2r_cartesian_pd.yaml
- item: 002 eq. (119)
  title: u = Jᵀ [Kp (p_d − p) + Kd (ṗ_d − ṗ)] + ĝ(q)
  code: rc2_control.laws.cartesian.CartesianPdVariant
  test: tests/unit/test_laws.py::test_cartesian_pd_laws_follow_a_circle
- item: 002 eqs. (120)-(124)
  title: 'Cartesian feedback linearisation, 002 eqs. (120)-(124):'
  code: rc2_control.laws.cartesian.CartesianFl
  test: tests/unit/test_laws.py::test_cartesian_fl_tracks_a_circle_with_linear_error_dynamics
  scenario: config/scenarios/planar_2r_cartesian_fl.yaml
- item: 002 eq. (174)
  title: Identify the fault of one actuator from its commanded torque and its (commanded-torque) residual.
  code: rc2_control.collision.fit_actuator_fault
  test: tests/unit/test_collision.py::test_actuator_fault_isolated_and_identified
- item: 002 eqs. (175)-(177)
  title: Generalised momentum p = M(q) qd (the quantity a momentum-observer residual tracks).
  code: rc2_control.model.RobotModel.momentum
  test: tests/unit/test_model.py::test_energy_and_momentum
- item: 002 eqs. (175)-(182)
  title: Generalised-momentum residual r (n,) of 002 eq. (178), discretised for sampled joint states.
  code: rc2_control.residual.MomentumResidual
  test: tests/unit/test_residual.py::test_step_response_is_first_order
  scenario: config/scenarios/planar_3r_collision_obstacle.yaml
- item: 002 eq. (178)
  title: Generalised-momentum residual r (n,) of 002 eq. (178), discretised for sampled joint states.
  code: rc2_control.residual.MomentumResidual
  test: tests/unit/test_residual.py::test_step_response_is_first_order
  scenario: config/scenarios/planar_3r_collision_obstacle.yaml
- item: 002 eqs. (184)-(187)
  title: 'The law ``base`` executed ``k`` times slower, uniformly: ``q_s(t) = q(t0 + (t - t0)/k)``.'
  code: rc2_planning.mintime.TimeScaled
  test: tests/unit/test_mintime.py::test_time_scaling_kinematics
- item: 002 eq. (187)
  title: Smallest duration T for which ``family(T)`` keeps ``|tau_i(t)| <= tau_max_i`` along the whole motion
  code: rc2_planning.mintime.min_time_torque
  test: tests/unit/test_mintime.py::test_pendulum_min_time_matches_closed_form
- item: 002 eq. (187)
  title: Minimum time of ``law``'s shape in closed form by uniform time scaling (no search).
  code: rc2_planning.mintime.min_time_uniform_scaling
  test: tests/unit/test_mintime.py::test_pendulum_min_time_matches_closed_form
- item: 002 eq. (187)
  title: 'Torque along a law slowed down k times, from the original torque: ``(tau - g)/k^2 + g``.'
  code: rc2_planning.mintime.scaled_torque
  test: tests/unit/test_mintime.py::test_time_scaling_torque_identity
- item: 002 eq. (189)
  title: Joint samples following the trajectory's positions (orientation ignored), every ``dt``.
  code: rc2_planning.cartesian.joint_trajectory_from_cartesian
  test: tests/unit/test_cartesian_path.py::test_position_ik_and_joint_trajectory_on_planar_2r
- item: 002 eq. (195)
  title: Cubic polynomial from ``q0`` to ``q1`` in ``duration`` with boundary velocities ``v0``, ``v1``.
  code: rc2_planning.timing.Cubic
  test: tests/unit/test_timing.py::test_quintic_normalised_form_and_derivatives
- item: 002 eq. (198)
  title: Quintic polynomial with boundary positions, velocities and accelerations.
  code: rc2_planning.timing.Quintic
  test: tests/unit/test_timing.py::test_quintic_normalised_form_and_derivatives
- item: 002 eqs. (199)-(201)
  title: 'Bang-bang profile: accelerate for T/2, decelerate for T/2 (002 eqs. (199)-(201)).'
  code: rc2_planning.timing.BangBang
  test: tests/unit/test_timing.py::test_min_time_formulas
- item: 002 eq. (205)
  title: Minimum time of a rest-to-rest motion of length ``distance`` under ``|qd| <= vmax, |qdd| <= amax``.
  code: rc2_planning.timing.trapezoidal_min_time
  test: tests/unit/test_timing.py::test_min_time_formulas
- item: 002 §1.3
  title: Iterative least-squares calibration of DH parameters from (joint readings, tip positions).
  code: rc2_control.calibration.calibrate
  test: tests/unit/test_calibration.py::test_spatial_calibration_recovers_identifiable_set
- item: 002 §1.3
  title: Estimate error against noise for the planar 3R arm (a_i and theta_i calibrated, tip (x, y) measured)
  code: rc2_control.calibration.noise_report
  test: tests/unit/test_calibration.py::test_noise_report_table
- item: 002 §2
  title: Joint position reaching the end-effector position ``p_target`` (damped least squares, Newton).
  code: rc2_planning.cartesian.solve_position_ik
  test: tests/unit/test_cartesian_path.py::test_position_ik_and_joint_trajectory_on_planar_2r
- item: 002 §2.3
  title: q̇ = K(J) (ẋ_d + K_p (x_d − x)) for the tip position in the arm's plane.
  code: rc2_control.laws.kinematic.KinematicCartesian
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_2r_001_task_p_control.yaml
- item: 002 §2.3.3
  title: Damping that is zero away from singularities and grows to ``mu_max`` at one.
  code: rc2_control.redundancy.adaptive_damping
  test: tests/unit/test_redundancy.py::test_adaptive_damping_zero_far_grows_near_singularity
- item: 002 §2.4.1
  title: Manipulability measure w = sqrt(det(J J^T)) = product of the singular values of J.
  code: rc2_control.kinematics.manipulability
  test: tests/unit/test_kinematics_laws.py::test_null_space_manipulability_objective_keeps_the_tip
- item: 002 §2.4.1
  title: H_range = 1/(2N) Σ ((q_i − q̄_i)/(q_max,i − q_min,i))² and its exact gradient.
  code: rc2_control.redundancy.joint_range_objective
  test: tests/unit/test_redundancy.py::test_joint_range_objective_gradient_and_descent
- item: 002 §2.4.1
  title: H(q) = sqrt(det(J J^T)) and its gradient (central differences), 002 §2.4.1.
  code: rc2_control.redundancy.manipulability_objective
  test: tests/unit/test_redundancy.py::test_manipulability_objective_matches_closed_form_2r
- item: 002 §2.4.1
  title: H(q) = min over robot points a(q) of ||a(q) − o||² (point obstacle o) and its gradient.
  code: rc2_control.redundancy.obstacle_distance_objective
  test: tests/unit/test_redundancy.py::test_obstacle_distance_objective_and_segment_distance
- item: 002 §2.4.2
  title: Columns of the non-singular m x m minor of J with the largest |det| (002 §2.4.2).
  code: rc2_control.redundancy.best_minor
  test: tests/unit/test_redundancy.py::test_reduced_gradient_executes_task_and_matches_minor_choice
- item: 002 §2.4.3
  title: Preferred acceleration q̈_0 = −∇H − K_D q̇ of 002 §2.4.3 (∇H = 0 when not given).
  code: rc2_control.redundancy.null_space_damping
  test: tests/unit/test_redundancy.py::test_acceleration_resolution_and_null_space_damping
- item: 002 §2.5.1
  title: 'Two tasks with strict priority: a frame''s absolute angle (task 1) above the tip path (task 2).'
  code: rc2_control.laws.kinematic.KinematicTaskPriority
  test: tests/unit/test_kinematics_laws.py::test_registered_and_velocity_mode
  scenario: config/scenarios/planar_3r_task_priority.yaml
- item: 002 §2.5.1
  title: Recursive task-priority solution (n,), tasks ordered from the highest priority.
  code: rc2_control.redundancy.task_priority
  test: tests/unit/test_redundancy.py::test_task_priority_two_equals_recursive
- item: 002 §2.5.2
  title: Recursive task-priority solution (n,), tasks ordered from the highest priority.
  code: rc2_control.redundancy.task_priority
  test: tests/unit/test_redundancy.py::test_task_priority_two_equals_recursive
- item: 002 §2.5.3
  title: 'Rank tests on the extended Jacobian: algorithmic singularity and conflicting tasks.'
  code: rc2_control.redundancy.check_tasks
  test: tests/unit/test_redundancy.py::test_algorithmic_singularity_planar_3r
- item: 002 §2.6
  title: 'Tip path under hard joint velocity bounds: SNS with time scaling of the path.'
  code: rc2_control.laws.kinematic.KinematicSns
  test: tests/unit/test_kinematics_laws.py::test_sns_law_bounds_and_time_scaling
  scenario: config/scenarios/planar_3r_sns.yaml
- item: 002 §2.6
  title: Saturation in the Null Space at velocity level.
  code: rc2_control.redundancy.sns_velocity
  test: tests/unit/test_redundancy.py::test_sns_never_exceeds_bounds_and_scales_only_when_it_must
- item: 002 §2.6.1
  title: Bounds on q̈ for one step of ``dt`` from position, velocity and acceleration bounds.
  code: rc2_control.qp_redundancy.joint_acceleration_bounds
  test: tests/unit/test_qp_redundancy.py::test_joint_acceleration_bounds_keep_one_step_inside_every_bound
- item: 002 §2.6.1
  title: Acceleration bounds Q̈_min = max(−A, (−V − q̇)/T_c), Q̈_max = min(A, (V − q̇)/T_c) (002 §2.6.1).
  code: rc2_control.redundancy.acceleration_bounds
  test: tests/unit/test_redundancy.py::test_sns_acceleration_level
- item: 002 §2.6.1
  title: Saturation in the Null Space at acceleration level.
  code: rc2_control.redundancy.sns_acceleration
  test: tests/unit/test_redundancy.py::test_sns_acceleration_level
- item: 002 §3
  title: 'rc2 bench torque_norms: torque envelopes of the three norms and the LQ law over 20 s'
  code: rc2_bringup.benchmarks.torque_norms.main
  test: tests/unit/test_torque_redundancy.py::test_plain_torque_norm_builds_up_torque_where_inverse_inertia_weighted_does_not
- item: 002 §3
  title: Does ``query`` select ``entry``? "002 eq. (N)" selects every 002 entry citing N (ranges included);
  code: rc2_bringup.course_cli.matches
  test: tests/unit/test_course_atlas.py::test_queries_by_equation_section_and_word
- item: 002 §3
  title: 'min ½ ‖τ‖² subject to J q̈ = ẍ_c: τ = (J M⁻¹)^# (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3.'
  code: rc2_control.laws.torque_redundancy.TorqueMinNorm
  test: tests/unit/test_torque_redundancy.py::test_plain_torque_norm_builds_up_torque_where_inverse_inertia_weighted_does_not
- item: 002 §3
  title: 'min ½ ‖τ‖²_{M⁻¹} subject to J q̈ = ẍ_c: τ = Jᵀ (J M⁻¹ Jᵀ)⁻¹ (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3.'
  code: rc2_control.laws.torque_redundancy.TorqueMinNormMinv
  test: tests/unit/test_torque_redundancy.py::test_laws_registered_and_equal_to_the_pure_functions
- item: 002 §3
  title: 'min ½ ‖τ‖²_{M⁻²} subject to J q̈ = ẍ_c: τ = M J^# (ẍ_c − J̇ q̇ + J M⁻¹ n), 002 §3.'
  code: rc2_control.laws.torque_redundancy.TorqueMinNormMinv2
  test: tests/unit/test_torque_redundancy.py::test_plain_torque_norm_builds_up_torque_where_inverse_inertia_weighted_does_not
- item: 002 §3
  title: Minimum ‖τ‖² torque solution of J q̈ = r̈ − J̇ q̇
  code: rc2_control.torque_redundancy.min_torque_norm
  test: tests/unit/test_torque_redundancy.py::test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares
- item: 002 §3
  title: Minimum ‖τ‖²_{M⁻¹} torque solution of J q̈ = r̈ − J̇ q̇
  code: rc2_control.torque_redundancy.min_torque_norm_minv
  test: tests/unit/test_torque_redundancy.py::test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares
- item: 002 §3
  title: Minimum ‖τ‖²_{M⁻²} torque solution of J q̈ = r̈ − J̇ q̇
  code: rc2_control.torque_redundancy.min_torque_norm_minv2
  test: tests/unit/test_torque_redundancy.py::test_torque_optimal_satisfies_kkt_and_matches_independent_least_squares
- item: 002 §3.1
  title: min ½ (q̈ − q̈₀)ᵀ M (q̈ − q̈₀), J q̈ = ẍ_c, q̈₀ = −K_null q̇; τ = M q̈ + n (002 §3.1, eqs. (22)-(25)
  code: rc2_control.laws.torque_redundancy.TorqueLq
  test: tests/unit/test_torque_redundancy.py::test_laws_registered_and_equal_to_the_pure_functions
- item: 002 §3.1
  title: Torque of the acceleration-level LQ problem min ½ (q̈ − q̈₀)ᵀ W (q̈ − q̈₀), J q̈ = ẍ.
  code: rc2_control.torque_redundancy.acceleration_lq
  test: tests/unit/test_torque_redundancy.py::test_acceleration_lq_realises_the_task
- item: 002 §3.1
  title: Solution of min ½ (x − x₀)ᵀ W (x − x₀) subject to J x = y (the linear-quadratic problem).
  code: rc2_control.torque_redundancy.lq_solve
  test: tests/unit/test_torque_redundancy.py::test_lq_solve_closed_form_eqs_22_25
- item: 002 §3.2
  title: 'QP with slack variables against SNS (benchmark: task error, violation, time per solve)'
  code: rc2_bringup.benchmarks.qp.main
  test: tests/unit/test_qp_redundancy.py::test_qp_never_has_a_larger_task_cost_than_sns
- item: 002 §5.3.2
  title: Standard body inertia matrices (parallelepiped, hollow cylinder)
  code: rc2_control.dynamics_extras.box_inertia
  test: tests/unit/test_dynamics_extras.py::test_box_inertia_eq_33_against_numerical_integration
- item: 002 §5.5.1
  title: Kinetic energy by the moving-frames algorithm (standard DH, frame i at the end of link i).
  code: rc2_control.dynamics_extras.moving_frames_kinetic_energy
  test: tests/unit/test_dynamics_extras.py::test_moving_frames_kinetic_energy_equals_the_model
- item: 002 §5.6
  title: CoM positions that statically balance a planar nR arm (g(q) ≡ 0 for every q).
  code: rc2_control.dynamics_extras.balancing_com_offsets
  test: tests/unit/test_dynamics_extras.py::test_static_balancing_conditions_zero_the_gravity_term
- item: 002 section 5.9
  title: Time derivative of the inertia matrix along qd, Mdot(q, qd) = C + C^T.
  code: rc2_control.model.RobotModel.inertia_dot
  test: tests/unit/test_model.py::test_mdot_minus_2c_is_skew
- item: 002 §5.9.2
  title: A factorisation S″ = S + α e₁ vᵀ (v ⟂ q̇, unit) with S″ q̇ = c(q, q̇) but Ṁ − 2S″ not skew.
  code: rc2_control.dynamics_extras.non_skew_factorisation
  test: tests/unit/test_dynamics_extras.py::test_non_standard_factorisations_s_prime_and_s_second
- item: 002 §5.9.2
  title: A non-standard S′ = S + α (u vᵀ − v uᵀ) with S′ q̇ = c(q, q̇) and Ṁ − 2S′ skew-symmetric.
  code: rc2_control.dynamics_extras.skew_preserving_factorisation
  test: tests/unit/test_dynamics_extras.py::test_non_standard_factorisations_s_prime_and_s_second
- item: 002 §6
  title: 'rc2 identify BAG --robot NAME: base parameters from a bag'
  code: rc2_bringup.identify_cli.main
  test: tests/unit/test_identification.py::test_rc2_identify_prints_the_table_from_a_bag
- item: 002 §6
  title: Finite Fourier series excitation trajectory within joint bounds
  code: rc2_control.identification.FourierTrajectory
  test: tests/unit/test_identification.py::test_fourier_excitation_derivatives_and_bounds
- item: 002 §6
  title: Filtered differentiation of sampled positions (q̇, q̈)
  code: rc2_control.identification.filtered_derivatives
  test: tests/unit/test_identification.py::test_filtered_second_difference_is_the_simulator_acceleration
- item: 002 §6
  title: Identify the base parameters from positions and actuator torques sampled every ``dt``.
  code: rc2_control.identification.identify
  test: tests/unit/test_identification.py::test_identification_recovers_the_urdf_base_parameters
- item: 002 §6
  title: Weighted least squares with per-joint noise estimate
  code: rc2_control.identification.weighted_least_squares
  test: tests/unit/test_identification.py::test_weighted_least_squares_on_a_synthetic_linear_model
- item: 002 §6.1
  title: The base parameters of a robot's regressor by QR with column pivoting (numerical, exact rank).
  code: rc2_control.dynamics_extras.base_parameters
  test: tests/unit/test_dynamics_extras.py::test_base_parameters_of_the_2r_arm_against_the_manual
- item: 002 §14.2.1
  title: Persistent-excitation ratio λmin/λmax of the windowed ⟨Gᵀ G⟩
  code: rc2_control.laws.adaptive_gravity.AdaptiveGravity.pe_ratio
  test: tests/unit/test_learning_laws.py::test_reduced_state_adaptive_tracking_learns_gravity_with_persistent_excitation
- item: 002 §14.3.3
  title: Reduced-state adaptive tracking (a_m known, a_g adapted), 002 §14.3.3 (module docstring).
  code: rc2_control.laws.adaptive_gravity.AdaptiveGravityTracking
  test: tests/unit/test_learning_laws.py::test_reduced_state_adaptive_tracking_learns_gravity_with_persistent_excitation
- item: 002 §20.3.3
  title: Per-joint threshold detection with minimum duration, hysteresis or latching, and isolation.
  code: rc2_control.collision.CollisionDetector
  test: tests/unit/test_collision.py::test_detector_threshold_min_duration_and_hysteresis
- item: 002 §20.3.3
  title: Contact force from the residual, F = pinv(J_c^T) r (least squares, minimum norm).
  code: rc2_control.collision.identify_force
  test: tests/unit/test_collision.py::test_contact_on_middle_link_isolated_and_identified
- item: 002 §20.3.3
  title: 'Isolation from one residual sample: the last joint whose |r_i| exceeds th_i.'
  code: rc2_control.collision.isolate
  test: tests/unit/test_collision.py::test_isolation_is_the_last_joint_over_threshold_in_the_episode
- item: 002 §21.0.4
  title: Smallest duration T for which ``family(T)`` keeps ``|tau_i(t)| <= tau_max_i`` along the whole motion
  code: rc2_planning.mintime.min_time_torque
  test: tests/unit/test_mintime.py::test_pendulum_min_time_matches_closed_form
- item: 002 §22.1
  title: Moore-Penrose pseudo-inverse J^# (n x m) by SVD with a rank tolerance.
  code: rc2_control.redundancy.pinv
  test: tests/unit/test_redundancy.py::test_pinv_penrose_conditions
- item: 002 §22.3
  title: A Denavit-Hartenberg table (one row per link/frame).
  code: rc2_control.kinematics.DHTable
  test: tests/unit/test_kinematics.py::test_planar_dh_matches_closed_form_001_eq29
- item: 002 §22.4.1
  title: Cubic timing law s(t) = 3 τ² − 2 τ³, τ = t / T clipped to [0, 1], and ṡ [1/s] (zero at both ends).
  code: rc2_control.laws.kinematic.cubic_timing
  test: tests/unit/test_kinematics_laws.py::test_cubic_timing
- item: 002 §22.4.1
  title: Cubic polynomial from ``q0`` to ``q1`` in ``duration`` with boundary velocities ``v0``, ``v1``.
  code: rc2_planning.timing.Cubic
  test: tests/unit/test_timing.py::test_quintic_normalised_form_and_derivatives
- item: 002 §22.4.2
  title: Quintic polynomial with boundary positions, velocities and accelerations.
  code: rc2_planning.timing.Quintic
  test: tests/unit/test_cartesian_path.py::test_straight_line_with_orientation
- item: 002 §22.5.1
  title: 'Bang-bang profile: accelerate for T/2, decelerate for T/2 (002 eqs. (199)-(201)).'
  code: rc2_planning.timing.BangBang
  test: tests/unit/test_timing.py::test_min_time_formulas
- item: 002 §22.5.2
  title: '``(cv, ca)`` of a rest-to-rest shape: peak speed ``cv L / T``, peak acceleration ``ca L / T^2``.'
  code: rc2_planning.sync.peak_factors
  test: tests/unit/test_timing.py::test_peaks_match_closed_form
- item: 002 §22.5.2
  title: Minimum time of a rest-to-rest motion of length ``distance`` under ``|qd| <= vmax, |qdd| <= amax``.
  code: rc2_planning.timing.trapezoidal_min_time
  test: tests/unit/test_timing.py::test_min_time_formulas
- item: 002 §22.5.3
  title: Trapezoidal velocity profile (bang-coast-bang acceleration) per joint, common duration.
  code: rc2_planning.timing.Trapezoidal
  test: tests/unit/test_cartesian_path.py::test_003_problem_4_8_half_circle
- item: 002 §22.5.5
  title: Minimum-time rest-to-rest profile under per-joint ``vmax``/``amax``, all joints ending together.
  code: rc2_planning.timing.Trapezoidal.from_limits
  test: tests/unit/test_timing.py::test_trapezoidal_from_limits_is_min_time_and_complies
- item: 002 §22.5.5
  title: Minimum-time trapezoidal motion under per-joint limits with every joint ending together.
  code: rc2_planning.timing.synchronized_trapezoidal
  test: tests/unit/test_timing.py::test_synchronized_trapezoidal_all_joints_finish_together
- item: 002 §22.5.5
  title: Minimum time of a rest-to-rest motion of length ``distance`` under ``|qd| <= vmax, |qdd| <= amax``.
  code: rc2_planning.timing.trapezoidal_min_time
  test: tests/unit/test_timing.py::test_min_time_formulas
- item: 003 §2
  title: 'Closed chains: actuated-joint Jacobian J_a − J_p H_p⁻¹ H_a'
  code: rc2_control.kinematics_extras.closed_chain_jacobian
  test: tests/unit/test_kinematics_extras.py::test_parallelogram_jacobian_closed_form_fd_and_implicit_function
- item: 003 §2
  title: 'Closed chains: passive joints by Newton on the closure constraints'
  code: rc2_control.kinematics_extras.solve_closure
  test: tests/unit/test_kinematics_extras.py::test_parallelogram_closure_and_forward_kinematics
- item: 003 (S2.1)
  title: 'Parallelogram arm: closure (ϑ2′ + ϑ3′ = π), forward kinematics, Jacobian'
  code: rc2_control.kinematics_extras.ParallelogramArm
  test: tests/unit/test_kinematics_extras.py::test_parallelogram_closure_and_forward_kinematics
- item: 003 §3
  title: Error bound of CLIK with the Jacobian transpose, λmax ẋ_max / (λmin² σ²)
  code: rc2_control.kinematics_extras.clik_transpose_error_bound
  test: tests/unit/test_kinematics_extras.py::test_clik_transpose_error_stays_within_the_bound
- item: 003 Problem 3.22
  title: Track x_d(t) with CLIK, forward-Euler integration on the grid ``times``.
  code: rc2_control.kinematics.clik_track
  test: tests/unit/test_kinematics.py::test_clik_problem_3_22
- item: 003 Problem 3.22
  title: Numerical IK by CLIK regulation to a constant target (ẋ_d = 0), Euler-integrated.
  code: rc2_control.kinematics.solve_ik
  test: tests/unit/test_kinematics.py::test_solve_ik_pinv_dls_transpose_converge_on_redundant_arm
- item: 003 Problem 4.1
  title: Quintic polynomial with boundary positions, velocities and accelerations.
  code: rc2_planning.timing.Quintic
  test: tests/unit/test_cartesian_path.py::test_straight_line_with_orientation
- item: 003 Problem 4.2
  title: Raised-cosine velocity law qd = k (1 - cos(2 pi t / t_f)), k = (q_f - q_i) / t_f (zero end accelerations).
  code: rc2_planning.timing.RaisedCosine
  test: tests/unit/test_timing.py::test_raised_cosine_is_003_problem_4_2
- item: 003 Problem 4.4
  title: Cubic spline through the points ``points[k]`` at ``times[k]`` with continuous acceleration.
  code: rc2_planning.multipoint.CubicSpline
  test: tests/unit/test_multipoint.py::test_spline_passes_waypoints_with_continuous_acceleration
- item: 003 Problem 4.6
  title: Linear segments between waypoints joined by parabolic blends of given durations.
  code: rc2_planning.multipoint.ParabolicBlend
  test: tests/unit/test_multipoint.py::test_parabolic_blend_structure
- item: 003 Problem 4.8
  title: 'Circular arc in space: centre ``c``, start point ``p0``, rotation ``angle`` about ``axis``.'
  code: rc2_planning.cartesian.CircularPath
  test: tests/unit/test_cartesian_path.py::test_003_problem_4_8_half_circle
- item: 003 (S7.2)
  title: 'Minimal parameters of the 2R arm (count checked: 4 + motor inertia)'
  code: rc2_control.dynamics_extras.base_parameters
  test: tests/unit/test_dynamics_extras.py::test_base_parameters_of_the_2r_arm_against_the_manual
- item: 003 Problem 8.13
  title: Robust (sliding) control of the 2R arm
  code: rc2_control.laws.robust
  test: tests/unit/test_laws.py::test_lyapunov_solution_of_the_robust_law
- item: 003 Problem 8.14
  title: Adaptive control of a load mass (Δπ1 = a1 mL, Δπ3 = a2 mL)
  code: rc2_control.laws.adaptive.Adaptive
  test: tests/unit/test_laws.py::test_adaptive_estimates_an_unknown_tip_payload
  scenario: config/scenarios/planar_2r_adaptive_payload.yaml
- item: 002 §17.3.5
  title: 'Equilibrium of impedance control against an elastic environment, r_E = (K_m + K_e)⁻¹ (K_m r_d + K_e r_e) (002 eqs. (147)-(149)).'
  code: rc2_control.interaction.impedance_equilibrium
  test: tests/integration/test_interaction_scenarios.py::test_impedance_wall_rests_at_r_E
  scenario: config/scenarios/planar_2r_impedance_wall.yaml
- item: 002 eqs. (140)-(142)
  title: 'Impedance control with force measurement: M_m ë + D_m ė + K_m e = F_r; free-space ω_n, ζ fitted from the bag.'
  code: rc2_control.laws.interaction.Impedance
  test: tests/integration/test_interaction_scenarios.py::test_impedance_free_space_step_has_the_designed_wn_and_zeta
  scenario: config/scenarios/planar_2r_impedance_wall.yaml
- item: 003 Problem 9.3
  title: 'Impedance in the rotated frame of a 45 deg plane: compliant along the normal, stiff along the surface (gains.frame_rpy).'
  code: rc2_control.laws.interaction.impedance_frame
  test: tests/integration/test_interaction_scenarios.py::test_impedance_wall_rests_at_r_E
  scenario: config/scenarios/planar_2r_impedance_wall.yaml
- item: 002 §16.2
  title: 'Admittance control: M_a ë_c + D_a ė_c + K_a e_c = F_r displaces the reference tracked by an inner position loop.'
  code: rc2_control.laws.interaction.Admittance
  test: tests/integration/test_interaction_scenarios.py::test_admittance_reference_is_displaced_as_the_model_predicts
  scenario: config/scenarios/planar_2r_admittance_wall.yaml
- item: 003 §9
  title: 'Force control with an inner position loop (PI force loop, anti-windup) on the redundant planar_3r.'
  code: rc2_control.laws.interaction.ForceControl
  test: tests/integration/test_interaction_scenarios.py::test_planar_3r_force_control_reaches_the_set_point
  scenario: config/scenarios/planar_3r_force_control_inner_loop.yaml
- item: 003 §9
  title: 'Contact never made: the force loop saturates at max_offset, bounded torques, saturated_steps on /diagnostics.'
  code: rc2_control.laws.interaction.ForceControl
  test: tests/integration/test_interaction_scenarios.py::test_force_control_without_contact_saturates_safely
  scenario: config/scenarios/planar_3r_force_control_inner_loop.yaml
- item: 002 §17
  title: '6-D Cartesian impedance (translation and orientation) of iiwa7 pressing on a table: rests at r_E with R = R_d.'
  code: rc2_control.laws.interaction.ImpedancePose
  test: tests/integration/test_interaction_scenarios.py::test_iiwa7_impedance_table_rests_at_the_6d_equilibrium
  scenario: config/scenarios/iiwa7_impedance_table.yaml
- item: 003 Problem 9.10
  title: 'Hybrid force/velocity control on a compliant plane: -50 N along y_c, 0.1 m/s along x_c.'
  code: rc2_control.laws.interaction.HybridForceVelocity
  test: tests/integration/test_interaction_scenarios.py::test_hybrid_force_velocity_holds_50_newtons_while_sliding
  scenario: config/scenarios/planar_2r_hybrid_force_velocity.yaml
- item: 002 §18.2
  title: 'Hybrid force/velocity control with selection matrices S_f, S_v and λ = S_f# h_e (002 §18.1-18.2).'
  code: rc2_control.laws.interaction.HybridForceVelocity
  test: tests/unit/test_interaction_control.py::test_hybrid_force_velocity_003_p9_10
  scenario: config/scenarios/planar_2r_hybrid_force_velocity.yaml
- item: 003 Problem 12.2
  title: Torus distance d3 of revolute configurations (each difference the short way round), the local planner's metric.
  code: rc2_planning.cspace.torus_distance
  test: tests/unit/test_motion_planning.py::test_torus_distance_d3
- item: 003 §12
  title: 'Fig. S12.2: C-obstacle raster of a planar arm and the connected components of C_free on the torus.'
  code: rc2_planning.cspace.CSpaceGrid
  test: tests/unit/test_motion_planning.py::test_three_configurations_in_disjoint_components
- item: 003 §12
  title: 'Fig. S12.3: PRM (samples, max neighbours, max distance) for the 2R arm from [-pi/4, 3pi/4] to [5pi/8, -pi/2].'
  code: rc2_planning.prm.PRM
  test: tests/integration/test_motion_planning_scenarios.py::test_planned_motion_collision_free_and_reaches_goal
  scenario: config/scenarios/planar_2r_prm.yaml
- item: 003 §12
  title: 'RRT and RRT-Connect on the configuration torus (the Fig. S12.3 problem).'
  code: rc2_planning.rrt.RRT
  test: tests/unit/test_motion_planning.py::test_planners_succeed_on_fig_s12_3
  scenario: config/scenarios/planar_2r_rrt.yaml
- item: 003 §12
  title: 'OMPL (PRM, RRT, RRTConnect) as a backend of the same planner interface.'
  code: rc2_planning.ompl_backend.OMPLPlanner
  test: tests/unit/test_planning_backends.py::test_ompl_and_rc2_backends_solve_the_same_problem_collision_free
- item: 003 §12
  title: 'Fig. S12.4: RRT for a unicycle with motion primitives (exact arcs), tracked by the diffdrive.'
  code: rc2_planning.rrt.UnicycleRRT
  test: tests/integration/test_motion_planning_scenarios.py::test_diffdrive_rrt_follows_the_unicycle_plan_without_collision
  scenario: config/scenarios/diffdrive_rrt.yaml
- item: 003 §12
  title: 'Fig. S12.5: local minimum of attractive + repulsive potentials (f = 0, Hessian > 0) and the randomised escape.'
  code: rc2_planning.potential.local_minimum_setup
  test: tests/unit/test_motion_planning.py::test_local_minimum_of_fig_s12_5_and_escape
- item: 003 §12
  title: 'Repulsive force k_r / eta^2 (1/eta - 1/eta0) grad eta (003 eq. (12.15)), attractive paraboloid / cone.'
  code: rc2_planning.potential.PotentialField
  test: tests/unit/test_motion_planning.py::test_forces_are_minus_gradients
- item: 003 §12
  title: 'Fig. S12.6: reactive potential fields from a laser scan for a disc robot (eta_i - rho) driving cmd_vel.'
  code: rc2_planning.potential.reactive_command
  test: tests/integration/test_motion_planning_scenarios.py::test_diffdrive_apf_laser_reaches_the_goal_without_collision
  scenario: config/scenarios/diffdrive_apf_laser.yaml
- item: 003 §12
  title: 'Fig. S12.7: navigation function on an occupancy grid, 1- and 2-adjacency, cell (1, 1) to (7, 7).'
  code: rc2_planning.navfn.navigation_function
  test: tests/integration/test_motion_planning_scenarios.py::test_grid_navigation_function_plans_match_the_pure_layer
  scenario: config/scenarios/grid_navigation_function.yaml
- item: 003 §3.7
  title: 6-D CLIK with the orientation error as axis-angle, unit quaternion or Euler angles (analytic Jacobian)
  code: rc2_control.ik.pose_task
  test: tests/unit/test_ik_spatial.py::test_clik_orientation_error_decays_exponentially_at_rate_K
  scenario: config/scenarios/iiwa7_null_space_posture.yaml
- item: 003 §2
  title: Euler angles ZYZ and RPY extracted right at their representation singularities
  code: rc2_control.orientation.euler_zyz
  test: tests/unit/test_orientation.py::test_euler_zyz_rebuilds_the_rotation_at_theta_0_and_pi
- item: 003 §3
  title: Joint-limited Levenberg-Marquardt inverse kinematics with seeded restarts (iiwa7, SCARA)
  code: rc2_control.ik.LevenbergMarquardtIK
  test: tests/unit/test_ik_spatial.py::test_lm_solves_200_random_reachable_poses_inside_the_limits
- item: 003 §3
  title: Decoupled position/orientation inverse kinematics of an S-R-S arm with a spherical wrist
  code: rc2_control.ik.SphericalWristIK
  test: tests/unit/test_ik_spatial.py::test_decoupled_srs_solution_recovers_the_configuration_and_only_valid_ones
- item: 002 eqs. (118)-(124)
  title: Cartesian J-transpose PD and feedback linearisation with a full pose reference (6-D error)
  code: rc2_control.laws.pose.PoseFl
  test: tests/unit/test_laws_iiwa7.py::test_law_runs_two_seconds_on_iiwa7_with_derived_gains
  scenario: config/scenarios/iiwa7_cartesian_pose.yaml
- item: 002 eqs. (75)-(93)
  title: Default gains from the believed inertia (Kp = ω² M̂_ii(q₀), Kd = 2ζω M̂_ii(q₀)) and the sampled-stability check at start-up
  code: rc2_control.gains.resolve_gains
  test: tests/node/test_controller_node.py::test_gains_not_given_are_derived_from_the_inertia_at_the_first_state
  scenario: config/scenarios/arm_pid_derived_gains.yaml
- item: 003 §4
  title: Straight SE(3) segments with the orientation by angle-axis (SLERP), timed pick and place on the SCARA
  code: rc2_planning.se3.SE3Segments
  test: tests/integration/test_spatial_scenarios.py::test_scara_pick_and_place_reaches_every_via_frame_on_time
  scenario: config/scenarios/scara_pick_and_place.yaml
- item: 002 §20.3.3
  title: Collision detection, isolation and identification on iiwa7 with contacts on different links
  code: rc2_control.collision.identify_force
  test: tests/unit/test_collision_iiwa7.py::test_contact_is_detected_isolated_and_identified
  scenario: config/scenarios/iiwa7_collision.yaml
- item: 002 §2.6
  title: SNS on iiwa7 with a 6-D pose task under joint velocity bounds
  code: rc2_control.laws.pose.PoseClik
  test: tests/unit/test_redundancy_iiwa7.py::test_sns_meets_the_velocity_limits_and_scales_the_pose_task_only_when_needed
  scenario: config/scenarios/iiwa7_sns.yaml
- item: 002 §13.5
  title: Repetitive trials restarted at the initial state (controller trials.* calls sim/reset between trials)
  code: rc2_control.laws.learning.TrialSchedule
  test: tests/integration/test_repetitive_learning_scenario.py::test_error_shrinks_trial_by_trial_with_exact_restarts
  scenario: config/scenarios/planar_2r_repetitive_learning.yaml
- item: 002 eqs. (94)-(99)
  title: Repetitive learning control through the nodes, error shrinking trial by trial as eq. (95) predicts
  code: rc2_control.laws.learning.RepetitiveLearning.end_trial
  test: tests/integration/test_repetitive_learning_scenario.py::test_error_shrinks_trial_by_trial_with_exact_restarts
  scenario: config/scenarios/planar_2r_repetitive_learning.yaml
- item: 003 Problem 5.3
  title: DC servomotor behind a current loop (time constant, torque constant, current limit) as a simulator actuator
  code: rc2_sim.actuators.DcMotor
  test: tests/unit/test_sim_actuators.py::test_step_response_is_the_first_order_closed_form
- item: 002 eq. (49)
  title: Motor inertia seen on the joint side, B_m = n_r² I_m, and the rigid model (M + B_m) q̈ + n = τ
  code: rc2_control.elastic.reflected_motor_inertia
  test: tests/unit/test_elastic_joints.py::test_stiff_joints_tend_to_the_rigid_model_with_motor_inertia
- item: 002 §5.8.3
  title: Elastic joints (spring between motor and link), reduced model and its link-motor oscillation
  code: rc2_control.elastic.ElasticJointRobot
  test: tests/unit/test_elastic_joints.py::test_free_link_motor_oscillation_has_the_two_mass_spring_period_and_keeps_momentum
- item: 002 §5.8.3
  title: Motor-side PD with gravity compensation for elastic joints, θ_d = q_d + K⁻¹ g(q_d)
  code: rc2_control.elastic.ElasticPdGravity
  test: tests/unit/test_elastic_joints.py::test_motor_side_pd_with_gravity_compensation_regulates_the_link_and_the_link_oscillates
- item: 002 §20
  title: Fault accommodation, a locked joint taken out of the Jacobian of a redundant arm
  code: rc2_control.laws.accommodation.KinematicFaultTolerant
  test: tests/unit/test_fault_accommodation.py::test_locked_joint_is_dropped_and_the_redundant_arm_keeps_its_task
- item: 002 §5.8.3
  title: Elastic joints in the simulator with motor-side PD + gravity compensation; link ringing against the rigid model
  code: rc2_control.laws.elastic.ElasticPdGravityLaw
  test: tests/integration/test_elastic_joints_scenario.py::test_elastic_link_reaches_the_set_point_and_rings_unlike_the_rigid_model
  scenario: config/scenarios/planar_2r_elastic_joints.yaml
- item: 002 §5.8.3
  title: Elastic transmission of the simulator (motor states integrated beside pybullet's links)
  code: rc2_sim.actuators.ElasticTransmission
  test: tests/unit/test_elastic_joints.py::test_simulator_elastic_joints_integrate_the_reduced_model_exactly
- item: 002 §20
  title: Fault accommodation through the nodes, planar_3r keeps its tip circle with a locked joint2
  code: rc2_control.laws.accommodation.KinematicFaultTolerant.accommodate
  test: tests/integration/test_fault_accommodation_scenario.py::test_locked_joint_is_taken_out_and_the_task_goes_on
  scenario: config/scenarios/planar_3r_fault_accommodation.yaml
- item: 003 Problem 5.3
  title: DC motor actuator of the sim node (actuator.*) end to end, recorded effort = current-loop recursion
  code: rc2_sim.nodes.sim_node.build_actuator
  test: tests/integration/test_actuator_scenario.py::test_applied_effort_lags_the_command_as_the_current_loop
  scenario: config/scenarios/planar_2r_pd_gravity.yaml
- item: 002 §20
  title: Torque-level fault accommodation, the failed joint floats and the task torque keeps τ_f = 0
  code: rc2_control.laws.accommodation.floating_joint_torque
  test: tests/unit/test_fault_accommodation.py::test_floating_joint_gets_no_torque_and_the_task_goes_on
- item: 002 §20
  title: Fault accommodation driven by the detector's run-time isolation (commanded-torque residual), one step of latency
  code: rc2_control.nodes.controller_node.ControllerNode.on_isolated_joint
  test: tests/integration/test_fault_accommodation_detected.py::test_detector_isolation_drives_the_accommodation
  scenario: config/scenarios/planar_3r_fault_accommodation_detected.yaml
- item: 002 eq. (49)
  title: The elastic planar_2r in the robot description (stiffness, rotor inertia, gear ratio → B_m)
  code: rc2_sim.actuators.elastic_from_description
  test: tests/unit/test_elastic_joints.py::test_robot_description_of_the_elastic_variant
  scenario: config/scenarios/planar_2r_elastic_joints.yaml
- item: 002 eq. (160)
  title: Thin-lens relation 1/Z + 1/z = 1/lambda (image and object distances).
  code: rc2_vision.camera_model.thin_lens_image_distance
  test: tests/unit/test_vision_pose.py::test_thin_lens_relation_002_eq_160
- item: 002 eqs. (161)-(162)
  title: Pinhole projection and its inverse with CameraInfo intrinsics; image-coordinate scaling.
  code: rc2_vision.camera_model.Intrinsics
  test: tests/unit/test_vision_pose.py::test_pinhole_intrinsics_match_the_simulator_camera_and_invert
- item: 002 eqs. (161)-(162)
  title: Rendered disc targets appear where the pinhole model projects them (< 0.5 px), moving or on a link.
  code: rc2_sim.targets.TargetMotion
  test: tests/node/test_vision_targets.py::test_a_moving_target_is_rendered_where_its_motion_puts_it
- item: 002 eqs. (165)-(166)
  title: Interaction matrix of a point feature (normalised coordinates, depth Z), stacked for several points.
  code: rc2_vision.interaction.points_matrix
  test: tests/unit/test_vision_interaction.py::test_point_matrix_is_the_derivative_of_the_normalised_projection
- item: 002 eq. (167)
  title: Interaction matrix of the distance between two image points.
  code: rc2_vision.interaction.distance_matrix
  test: tests/unit/test_vision_interaction.py::test_distance_matrix_is_002_eq_167_and_the_derivative
- item: 002 eq. (168)
  title: Image moments m_ij of a region and of a point set, with their interaction matrix.
  code: rc2_vision.interaction.moment_matrix
  test: tests/unit/test_vision_interaction.py::test_moment_matrix_is_the_derivative_of_the_point_moments
- item: 002 eqs. (169)-(170)
  title: Image Jacobian J = L J_c(q) of an eye-in-hand camera on a robot frame.
  code: rc2_vision.interaction.image_jacobian
  test: tests/unit/test_vision_interaction.py::test_image_jacobian_through_the_scara_arm_is_the_derivative_over_q
- item: 002 eqs. (169)-(170)
  title: Eye-to-hand image Jacobian L J_eq(q), fixed camera watching a target on the arm.
  code: rc2_vision.interaction.fixed_camera_jacobian
  test: tests/unit/test_vision_interaction.py::test_eye_to_hand_image_jacobian_is_the_derivative_over_q
  scenario: config/scenarios/fixed_camera_ibvs.yaml
- item: 002 eq. (171)
  title: IBVS as resolved velocity, v = -lambda L^+ (s - s*) with L at the current, desired or mean features.
  code: rc2_vision.control.IBVS
  test: tests/integration/test_vision_scenarios.py::test_scara_ibvs_with_desired_interaction_follows_the_exponential
  scenario: config/scenarios/scara_ibvs.yaml
- item: 002 §19.2
  title: Eye-in-hand IBVS on scara from rendered images, feature error decaying as exp(-lambda t).
  code: rc2_vision.nodes.visual_servo_node.VisualServoNode
  test: tests/integration/test_vision_scenarios.py::test_scara_ibvs_converges_exponentially_on_rendered_images
  scenario: config/scenarios/scara_ibvs.yaml
- item: 002 §19.2
  title: Eye-to-hand IBVS, a fixed camera and a disc target carried by scara's tool.
  code: rc2_vision.nodes.visual_servo_node.VisualServoNode.camera_jacobian
  test: tests/integration/test_vision_scenarios.py::test_fixed_camera_ibvs_eye_to_hand
  scenario: config/scenarios/fixed_camera_ibvs.yaml
- item: 002 §19.2
  title: IBVS with a full 6-DOF camera motion on the 7-joint iiwa7.
  code: rc2_vision.control.IBVS.joint_velocity
  test: tests/integration/test_vision_scenarios.py::test_iiwa7_ibvs_full_6dof_camera_motion
  scenario: config/scenarios/iiwa7_ibvs.yaml
- item: 002 eqs. (172)-(173)
  title: Task sequencing of two visual tasks, the second in the null space of the first.
  code: rc2_vision.control.task_sequencing
  test: tests/unit/test_vision_servo.py::test_task_sequencing_regulates_the_centroid_first_002_eqs_172_173
- item: 003 Problem 10.1
  title: Pose from four coplanar points, homography by SVD and the closest rotation (Procrustes, S10.1).
  code: rc2_vision.pose.pose_from_coplanar_points
  test: tests/unit/test_vision_pose.py::test_pose_from_coplanar_points_agrees_with_opencv_solvepnp_on_noisy_points
- item: 003 Problem 10.4
  title: Iterative pose estimation with the inverse image Jacobian, two point features.
  code: rc2_vision.pose.IterativePoseEstimator
  test: tests/integration/test_vision_scenarios.py::test_scara_pose_estimation_003_p10_4
  scenario: config/scenarios/scara_pose_estimation.yaml
- item: 003 Problem 10.5
  title: Iterative pose estimation from a segment feature [x_m, y_m, L, alpha], on a rendered segment target.
  code: rc2_vision.pose.IterativePoseEstimator
  test: tests/unit/test_vision_render.py::test_003_p10_4_p10_5_estimation_on_a_rendered_image
- item: 003 Problem 10.6
  title: IBVS with PD + gravity compensation for a torque-controlled arm.
  code: rc2_vision.control.PDGravity
  test: tests/unit/test_vision_servo.py::test_scara_pd_plus_gravity_visual_servoing_003_p10_6_p10_7
- item: 003 Problem 10.7
  title: PBVS with PD + gravity compensation (diagonal gains) on the torque-controlled scara.
  code: rc2_vision.control.PDGravity
  test: tests/integration/test_vision_scenarios.py::test_scara_pbvs_torque_pd_gravity
  scenario: config/scenarios/scara_pbvs_torque.yaml
- item: 003 Problem 10.8
  title: PBVS as resolved velocity, the camera moving on a straight line to the goal.
  code: rc2_vision.control.PBVS
  test: tests/integration/test_vision_scenarios.py::test_scara_pbvs_moves_the_camera_on_a_straight_line
  scenario: config/scenarios/scara_pbvs.yaml
