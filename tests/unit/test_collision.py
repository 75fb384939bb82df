"""Collision detection, isolation, identification and actuator-fault logic (002 §20.3, eq. (174))."""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.collision import (
    CollisionDetector,
    calibrate_thresholds,
    default_contact_points,
    fit_actuator_fault,
    identify_force,
    isolate,
    joint_child_links,
    point_jacobian,
)
from rc2_control.model import RobotModel
from rc2_control.residual import MomentumResidual
from tests.unit.test_residual import DT, NOISE_TOL, pd_tracking, run_residual, simulate

# Identification inverts J_c^T: with an exact residual the only error is round-off amplified by the
# condition number of J_c (< 1e3 in the configurations used), so 1e-6 N is generous.
FORCE_TOL = 1e-6  # [N]
# The fault fit with the residual's own dynamics is exact up to round-off (perfect model, affine fault).
FIT_TOL = 1e-6


def test_detector_threshold_min_duration_and_hysteresis() -> None:
    det = CollisionDetector([1.0, 2.0], min_duration_s=0.003, release_ratio=0.5)
    t = np.arange(20) * DT
    r = np.zeros((20, 2))
    r[5:12, 1] = 2.5   # joint 2 above its threshold 2.0 from sample 5
    r[12:15, 1] = 1.5  # below the threshold but above the release level 1.0: stays detected
    states = [det.step(tk, rk) for tk, rk in zip(t, r)]
    detected = [s.detected for s in states]
    # exceeded at t = 5 ms, held for 3 ms -> declared at sample 8
    assert detected[:8] == [False] * 8 and all(detected[8:15]) and not any(detected[15:])
    assert states[8].changed and states[8].onset_s == pytest.approx(t[8])
    assert states[8].first_exceed_s == pytest.approx(t[5])
    assert states[8].isolated_joint == 1
    assert states[15].changed and states[15].isolated_joint is None


def test_detector_short_spike_is_ignored_and_latch_holds() -> None:
    det = CollisionDetector(1.0, n=2, min_duration_s=0.002)
    assert not det.step(0.000, [1.5, 0.0]).detected
    assert not det.step(0.001, [0.0, 0.0]).detected  # spike of one sample < 2 ms: ignored
    latched = CollisionDetector(1.0, n=2, latch=True)
    assert latched.step(0.0, [0.0, 1.2]).detected
    assert latched.step(0.001, [0.0, 0.0]).detected
    latched.reset()
    assert not latched.step(0.002, [0.0, 0.0]).detected


def test_isolation_is_the_last_joint_over_threshold_in_the_episode() -> None:
    det = CollisionDetector([0.5, 0.5, 0.5])
    s0 = det.step(0.000, [0.8, 0.0, 0.0])   # joint 1 crosses first (longest lever arm)
    s1 = det.step(0.001, [1.2, 0.7, 0.0])   # then joint 2
    s2 = det.step(0.002, [1.5, 0.3, 0.0])   # joint 2 back below: isolation keeps the episode maximum
    assert (s0.isolated_joint, s1.isolated_joint, s2.isolated_joint) == (0, 1, 1)
    assert isolate([0.8, 0.0, 0.6], 0.5) == 2
    assert isolate([0.1, 0.2, 0.3], 0.5) is None


def test_contact_on_middle_link_isolated_and_identified() -> None:
    """A force at a point of link 2 of planar_3r: r_3 stays at zero, r ~ J_c^T F, F recovered."""
    model = RobotModel.from_robot("planar_3r")
    point = np.array([0.3, 0.0, 0.0])  # on link 2, 0.3 m from joint 2 [m]
    F = np.array([-4.0, 0.0, 6.0])     # in the arm's x-z plane [N]
    t0 = 0.2

    def ext(t: float, q: np.ndarray) -> np.ndarray:
        return point_jacobian(model, q, "link2", point).T @ F if t >= t0 - 1e-12 else np.zeros(3)

    q0 = np.array([0.3, 0.6, -0.4])
    t, Q, V, TAU = simulate(model, q0, np.zeros(3), 400, pd_tracking(model, 0.2, 1.0, q0), ext)
    K = 200.0
    R = run_residual(MomentumResidual(model, K), Q, V, TAU)
    assert np.max(np.abs(R[:, 2])) < NOISE_TOL  # nothing beyond the collided link
    det = CollisionDetector([0.5, 0.5, 0.5])
    states = [det.step(tk, rk) for tk, rk in zip(t, R)]
    onset = next(s for s in states if s.detected)
    assert t0 < onset.onset_s < t0 + 0.02  # a few ms at K = 200 1/s for these torques
    assert states[-1].isolated_joint == 1
    # After 10 time constants the residual equals J_c^T F up to e^-10 of it plus the change of J_c^T F
    # during the last time constant (the arm moves): compare at the last sample, known state.
    k = len(t) - 1
    Jc = point_jacobian(model, Q[k - 1], "link2", point)  # force of the last interval, at its start state
    tau_ext_recent = np.array([point_jacobian(model, Q[j], "link2", point).T @ F for j in range(k - 50, k)])
    drift = np.max(np.ptp(tau_ext_recent, axis=0))  # how much tau_ext changed in the last 50 ms
    assert np.max(np.abs(R[k] - Jc.T @ F)) < drift + 1e-3
    # identification from an exact J_c^T F
    assert np.max(np.abs(identify_force(Jc, Jc.T @ F) - F)) < FORCE_TOL


def test_identification_planar_tip_force_rp() -> None:
    """rp_planar tip, 20 N perpendicular to link 2: F = pinv(J^T) J^T F (issue 6 scenario geometry)."""
    model = RobotModel.from_robot("rp_planar")
    q = np.array([0.4, 0.9])
    Jc = point_jacobian(model, q, "tip")
    assert np.allclose(Jc, model.jacobian(q, "tip")[:3])
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    F = 20.0 * np.array([-s1, 0.0, c1])  # perpendicular to the link direction (c1, 0, s1)
    tau = Jc.T @ F
    # closed form: the normal force gives torque q2 * 20 on joint 1 and nothing along the prismatic joint
    assert tau == pytest.approx([0.9 * 20.0, 0.0], abs=1e-12)
    assert identify_force(Jc, tau) == pytest.approx(F, abs=FORCE_TOL)


def test_point_jacobian_matches_finite_difference() -> None:
    model = RobotModel.from_robot("planar_3r")
    q = np.array([0.2, -0.5, 0.9])
    point = np.array([0.1, 0.0, 0.02])
    Jc = point_jacobian(model, q, "link3", point)

    def pos(qq: np.ndarray) -> np.ndarray:
        T = model.fk(qq, "link3")
        return T[:3, :3] @ point + T[:3, 3]

    eps = 1e-6
    J_fd = np.column_stack([(pos(q + eps * e) - pos(q - eps * e)) / (2 * eps) for e in np.eye(3)])
    assert np.max(np.abs(Jc - J_fd)) < 1e-8  # central difference error ~ eps^2


def test_default_contact_points_are_distal_ends() -> None:
    model = RobotModel.from_robot("planar_3r")
    pts = default_contact_points(model, ["link1", "link2", "link3"], "tip", np.array([0.3, 0.2, 0.1]))
    for frame, p in pts:
        assert frame.startswith("link")
        assert p == pytest.approx([0.5, 0.0, 0.0], abs=1e-12)  # L = 0.5 m links
    assert joint_child_links(model.urdf_path)["joint2"] == "link2"


def test_calibrate_thresholds() -> None:
    R = np.array([[0.1, -0.2], [-0.3, 0.05], [0.2, 0.1]])
    assert calibrate_thresholds(R, factor=1.5, min_threshold=0.01) == pytest.approx([0.45, 0.3])
    assert calibrate_thresholds(np.zeros((5, 2)), min_threshold=[0.5, 1.0]) == pytest.approx([0.5, 1.0])
    with pytest.raises(ValueError):
        calibrate_thresholds(R, factor=0.5)
    with pytest.raises(ValueError):
        calibrate_thresholds(np.zeros((0, 2)))


@pytest.mark.parametrize(("kind", "eps", "bias"), [("bias", 1.0, 2.0), ("partial", 0.6, 0.0), ("total", 0.0, 0.0)])
def test_actuator_fault_isolated_and_identified(kind: str, eps: float, bias: float) -> None:
    """A fault on actuator 2 of planar_2r (002 eq. (174)): commanded-torque residual isolates joint 2."""
    model = RobotModel.from_robot("planar_2r")
    t_fault = 0.3
    q0 = np.array([0.2, 0.4])
    law = pd_tracking(model, 0.5, 1.0, q0)
    u_cmd: list[np.ndarray] = []

    def applied(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        u = law(t, q, v)
        u_cmd.append(u.copy())
        if t >= t_fault - 1e-12:
            u = u.copy()
            u[1] = eps * u[1] + bias
        return u

    t, Q, V, _applied = simulate(model, q0, np.zeros(2), 900, applied)
    U = np.array(u_cmd)
    R = run_residual(MomentumResidual(model, 100.0), Q, V, U)  # fed the COMMANDED torque
    assert np.max(np.abs(R[:, 0])) < NOISE_TOL  # decoupled: joint 1 sees nothing
    det = CollisionDetector([0.5, 0.5])
    states = [det.step(tk, rk) for tk, rk in zip(t, R)]
    assert not any(s.detected for s, tk in zip(states, t) if tk <= t_fault)
    assert states[-1].detected and states[-1].isolated_joint == 1
    # exact fit of the residual's dynamics from a window starting at the detection (r already non-zero)
    k_det = next(k for k, s in enumerate(states) if s.detected)
    fit = fit_actuator_fault(U[k_det - 1:, 1], R[k_det:, 1], alpha=1 - np.exp(-100.0 * DT))
    assert fit.efficiency == pytest.approx(eps, abs=FIT_TOL)
    assert fit.bias == pytest.approx(bias, abs=FIT_TOL)
    # static fit after 10 time constants: biased by the residual's 10 ms lag while u changes at 1 Hz
    k0 = round((t_fault + 0.1) / DT)
    static = fit_actuator_fault(U[k0 - 1:, 1], R[k0:, 1])
    assert static.efficiency == pytest.approx(eps, abs=0.05)
