"""Kinematics (rc2_control.kinematics): DH tables vs closed forms and the URDF, Jacobians, IK, CLIK.

References: 001 Task 1.1 (modified DH table), eqs. (29), (31); 003 (2.52), (2.91)-(2.92), (S2.3), (S3.3),
Problem 3.22, (3.70), (3.76).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import kinematics as kin
from rc2_control.model import RobotModel

EXACT = 1e-12  # closed forms vs products of a few 4x4 matrices: round-off only
FD_TOL = 1e-7  # central differences with h = 1e-6: truncation ~h² |f'''| ~ 1e-12, cancellation ~eps/h ~ 1e-10
MODEL_TOL = 1e-10  # Pinocchio vs our DH walk: both exact, different operation order


def spatial_table(convention: kin.Convention) -> kin.DHTable:
    """A 5-row spatial chain with twists, offsets and a prismatic joint (not a real robot)."""
    return kin.DHTable(a=(0.1, 0.4, 0.05, 0.0, 0.2), alpha=(math.pi / 2, 0.0, -math.pi / 2, 0.3, 0.0),
                       d=(0.3, 0.0, 0.2, 0.1, 0.05), theta=(0.0, 0.2, 0.0, -0.1, 0.0), joint_types="RRPRR",
                       convention=convention)


def fd_jacobian(table: kin.DHTable, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Finite-difference geometric Jacobian: linear part from positions, angular from S(ω) = Ṙ R^T."""
    J = np.zeros((6, q.shape[0]))
    for i in range(q.shape[0]):
        e = np.zeros_like(q)
        e[i] = h
        Tp, Tm = table.fk(q + e), table.fk(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        S = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ table.fk(q)[:3, :3].T
        J[3:, i] = [S[2, 1], S[0, 2], S[1, 0]]
    return J


# --- DH tables -------------------------------------------------------------------------------------------


def test_planar_dh_matches_closed_form_001_eq29() -> None:
    """001 eq. (29): x = L1 c1 + L2 c12, y = L1 s1 + L2 s12 (standard table and 001's modified table)."""
    q = np.array([0.7, -1.1])
    x = 1.0 * math.cos(0.7) + 0.6 * math.cos(-0.4)
    y = 1.0 * math.sin(0.7) + 0.6 * math.sin(-0.4)
    for table in (kin.planar_dh((1.0, 0.6)), kin.planar_2r_modified_dh()):
        assert np.allclose(table.position(q), [x, y, 0.0], atol=EXACT)
        assert math.atan2(table.fk(q)[1, 0], table.fk(q)[0, 0]) == pytest.approx(-0.4, abs=EXACT)
    assert kin.planar_2r_modified_dh().n_joints == 2


def test_dh_transform_standard_row() -> None:
    """003 (2.52): A = [[cθ, −sθ cα, sθ sα, a cθ], [sθ, cθ cα, −cθ sα, a sθ], [0, sα, cα, d], [0, 0, 0, 1]]."""
    a, al, d, th = 0.3, 0.7, 0.2, -0.4
    A = kin.DHTable(a=(a,), alpha=(al,), d=(d,), theta=(th,)).fk([0.0])
    c, s, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
    ref = np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]])
    assert np.allclose(A, ref, atol=EXACT)
    M = kin.DHTable(a=(a,), alpha=(al,), d=(d,), theta=(th,), convention="modified").fk([0.0])
    assert np.allclose(M, kin.rot_x(al) @ kin.trans_x(a) @ kin.rot_z(th) @ kin.trans_z(d), atol=EXACT)


def test_dh_table_validation() -> None:
    with pytest.raises(ValueError, match="equal length"):
        kin.DHTable(a=(1.0,), alpha=(0.0, 0.0), d=(0.0,), theta=(0.0,))
    with pytest.raises(ValueError, match="joint_types"):
        kin.DHTable(a=(1.0,), alpha=(0.0,), d=(0.0,), theta=(0.0,), joint_types="X")
    with pytest.raises(ValueError, match="2 elements"):
        kin.planar_dh((1.0, 1.0)).fk([0.0])
    table = spatial_table("standard")
    assert table.with_parameters(table.parameters()) == table


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_geometric_jacobian_matches_finite_differences(convention: kin.Convention) -> None:
    rng = np.random.default_rng(0)
    table = spatial_table(convention)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, table.n_joints)
        assert np.allclose(table.jacobian(q), fd_jacobian(table, q), atol=FD_TOL)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_jacobian_dot_qd_matches_finite_differences(convention: kin.Convention) -> None:
    """J̇ q̇ = d/dt J(q + t q̇) q̇ at t = 0."""
    rng = np.random.default_rng(1)
    table = spatial_table(convention)
    h = 1e-6
    for _ in range(10):
        q, qd = rng.uniform(-1.5, 1.5, 5), rng.uniform(-2, 2, 5)
        fd = (table.jacobian(q + h * qd) - table.jacobian(q - h * qd)) @ qd / (2 * h)
        assert np.allclose(table.jacobian_dot_qd(q, qd), fd, atol=1e-6)


def test_scara_direct_kinematics_and_analytic_jacobian() -> None:
    """003 (S2.3) direct kinematics and (S3.3) analytical Jacobian of the SCARA (a1 = a2 = 0.5)."""
    a1 = a2 = 0.5
    table = kin.scara_dh(a1, a2)
    q = np.array([0.3, -0.8, 0.25, 0.6])
    c1, s1 = math.cos(0.3), math.sin(0.3)
    c12, s12, c124, s124 = math.cos(-0.5), math.sin(-0.5), math.cos(0.1), math.sin(0.1)
    ref = np.array([[c124, -s124, 0, a1 * c1 + a2 * c12], [s124, c124, 0, a1 * s1 + a2 * s12], [0, 0, 1, 0.25],
                    [0, 0, 0, 1]])
    assert np.allclose(table.fk(q), ref, atol=EXACT)
    J = table.jacobian(q)
    JA = np.array([[-a1 * s1 - a2 * s12, -a2 * s12, 0, 0], [a1 * c1 + a2 * c12, a2 * c12, 0, 0], [0, 0, 1, 0],
                   [1, 1, 0, 1]])
    assert np.allclose(J[[0, 1, 2, 5]], JA, atol=EXACT)
    assert np.allclose(J[[3, 4]], 0.0, atol=EXACT)  # "inherently impossible to rotate about x and y"


# --- URDF (RobotModel) ------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot,lengths", [("planar_2r", (1.0, 0.6)), ("planar_3r", (0.5, 0.5, 0.5))])
def test_urdf_planar_pose_and_jacobians_match_dh(robot: str, lengths: tuple[float, ...]) -> None:
    """The URDF arm in the world x-z plane equals the course-plane DH table; 001 eqs. (29), (31)."""
    model = RobotModel.from_robot(robot)
    table = kin.planar_dh(lengths)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, len(lengths)), rng.uniform(-2, 2, len(lengths))
        T = table.fk(q)
        pose = kin.planar_pose(model, q)
        assert np.allclose(pose[:2], T[:2, 3], atol=MODEL_TOL)
        assert kin.wrap_angle(pose[2] - math.atan2(T[1, 0], T[0, 0])) == pytest.approx(0.0, abs=MODEL_TOL)
        J = table.jacobian(q)
        assert np.allclose(kin.planar_jacobian(model, q), J[[0, 1, 5]], atol=MODEL_TOL)
        assert np.allclose(kin.planar_jacobian_dot_qd(model, q, qd), table.jacobian_dot_qd(q, qd)[[0, 1, 5]],
                           atol=MODEL_TOL)
    if robot == "planar_2r":  # 001 eq. (31) literally
        q = np.array([0.4, 0.9])
        J31 = np.array([[-0.6 * math.sin(1.3) - math.sin(0.4), -0.6 * math.sin(1.3)],
                        [0.6 * math.cos(1.3) + math.cos(0.4), 0.6 * math.cos(1.3)]])
        assert np.allclose(kin.planar_jacobian(model, q)[:2], J31, atol=MODEL_TOL)


def test_planar_points() -> None:
    pts = kin.planar_points((1.0, 0.6), [math.pi / 2, -math.pi / 2])
    assert np.allclose(pts, [[0, 0], [0, 1.0], [0.6, 1.0]], atol=EXACT)


# --- analytic Jacobian, manipulability ----------------------------------------------------------------------


@pytest.mark.parametrize("convention", ["zyz", "rpy"])
def test_analytic_jacobian_gives_euler_rates(convention: str) -> None:
    """J_A q̇ = d/dt (p, phi) with phi the Euler angles of the end-effector frame (003 ch. 3)."""
    table = spatial_table("standard")
    extract = kin.euler_zyz if convention == "zyz" else kin.euler_rpy
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5)
        phi = extract(table.fk(q)[:3, :3])
        JA = kin.analytic_jacobian(table.jacobian(q), phi, convention)  # type: ignore[arg-type]
        rate = (extract(table.fk(q + h * qd)[:3, :3]) - extract(table.fk(q - h * qd)[:3, :3])) / (2 * h)
        assert np.allclose(JA[3:] @ qd, rate, atol=1e-6)
        assert np.allclose(JA[:3], table.jacobian(q)[:3], atol=EXACT)


def test_euler_round_trip_and_representation_singularity() -> None:
    R = (kin.rot_z(0.3) @ kin.rot_x(0.0) @ np.array([[math.cos(0.5), 0, math.sin(0.5), 0], [0, 1, 0, 0],
                                                    [-math.sin(0.5), 0, math.cos(0.5), 0], [0, 0, 0, 1]])
         @ kin.rot_x(0.2))[:3, :3]
    assert np.allclose(kin.euler_rpy(R), [0.3, 0.5, 0.2], atol=EXACT)
    assert abs(np.linalg.det(kin.euler_rate_matrix([0.1, math.pi / 2, 0.0], "rpy"))) < EXACT  # det T = −cθ
    with pytest.raises(ValueError, match="representation singularity"):
        kin.analytic_jacobian(np.eye(6), [0.1, 0.0, 0.0], "zyz")


def test_manipulability_2r_closed_form() -> None:
    """w = l1 l2 |sin q2| for the 2R arm; zero at the stretched singularity."""
    table = kin.planar_dh((1.0, 0.6))
    assert kin.manipulability(table.jacobian([0.2, 1.1])[:2]) == pytest.approx(0.6 * math.sin(1.1), rel=1e-12)
    assert kin.manipulability(table.jacobian([0.2, 0.0])[:2]) < EXACT


# --- analytic IK -----------------------------------------------------------------------------------------------


def test_ik_planar_2r_both_elbows_and_reach() -> None:
    table = kin.planar_dh((1.0, 0.6))
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0])])
        x, y = table.position(q)[:2]
        sol = kin.ik_planar_2r(x, y, 1.0, 0.6, elbow=1 if q[1] > 0 else -1)
        assert np.allclose(kin.wrap_angle(sol - q), 0.0, atol=1e-9)
        other = kin.ik_planar_2r(x, y, 1.0, 0.6, elbow=-1 if q[1] > 0 else 1)
        assert np.allclose(table.position(other)[:2], [x, y], atol=1e-9)
    with pytest.raises(ValueError, match="out of reach"):
        kin.ik_planar_2r(1.7, 0.0, 1.0, 0.6)
    with pytest.raises(ValueError, match="out of reach"):
        kin.ik_planar_2r(0.3, 0.0, 1.0, 0.6)


def test_ik_planar_3r_rp_and_scara_round_trips() -> None:
    rng = np.random.default_rng(5)
    arm3 = kin.planar_dh((0.5, 0.5, 0.5))
    scara = kin.scara_dh(0.5, 0.5)
    rp = RobotModel.from_robot("rp_planar")
    for _ in range(20):
        q = rng.uniform(-3, 3, 3)
        q[1] = abs(q[1]) + 0.05
        T = arm3.fk(q)
        sol = kin.ik_planar_3r(T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]), 0.5, 0.5, 0.5)
        assert np.allclose(kin.wrap_angle(sol - q), 0.0, atol=1e-9)
        qs = np.array([q[0], q[1], rng.uniform(0, 0.3), q[2]])
        Ts = scara.fk(qs)
        sol = kin.ik_scara(Ts[:3, 3], math.atan2(Ts[1, 0], Ts[0, 0]), 0.5, 0.5)
        assert np.allclose(kin.wrap_angle(sol - qs), 0.0, atol=1e-9)
        qrp = np.array([q[0], rng.uniform(0.3, 1.5)])
        x, y, _ = kin.planar_pose(rp, qrp)
        assert np.allclose(kin.wrap_angle(kin.ik_rp_planar(x, y) - qrp), 0.0, atol=1e-9)


# --- CLIK ------------------------------------------------------------------------------------------------------

# 003 Problem 3.22: SCARA, x = (p, phi), straight segment from xd(0) = [0.7 0 0 0] to xd(2) = [0 0.8 0.5 pi/2]
# (the timing law is lost in the extraction: a quintic is used), K = diag{500, 500, 500, 100}, 1 ms Euler.
X0, X1, T_END = np.array([0.7, 0.0, 0.0, 0.0]), np.array([0.0, 0.8, 0.5, math.pi / 2]), 2.0
INVERSE_ERROR_BOUND = 5e-5  # Fig. S3.7: position error ~2e-6 m, orientation ~1.5e-5 rad; norm of both, margin 3
TRANSPOSE_ERROR_BOUND = 0.02  # Fig. S3.9: ~0.01 m peak for the transpose scheme; margin 2
STEADY_STATE = 1e-6  # 0.5 s after the end both schemes have converged (errors "vanish at steady state")


def _quintic(t: float) -> tuple[float, float]:
    s = min(max(t / T_END, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / T_END if t < T_END else 0.0


def _scara_task(q: np.ndarray) -> np.ndarray:
    T = kin.scara_dh(0.5, 0.5).fk(q)
    return np.array([T[0, 3], T[1, 3], T[2, 3], q[0] + q[1] + q[3]])


def _scara_jacobian(q: np.ndarray) -> np.ndarray:
    return kin.scara_dh(0.5, 0.5).jacobian(q)[[0, 1, 2, 5]]


@pytest.mark.parametrize("method,bound", [("inverse", INVERSE_ERROR_BOUND), ("transpose", TRANSPOSE_ERROR_BOUND)])
def test_clik_problem_3_22(method: kin.ClikMethod, bound: float) -> None:
    q0 = kin.ik_scara(X0[:3], X0[3], 0.5, 0.5)
    times = np.arange(0.0, 2.5, 1e-3)
    _, errs = kin.clik_track(_scara_task, _scara_jacobian, q0, times, lambda t: X0 + _quintic(t)[0] * (X1 - X0),
                             lambda t: _quintic(t)[1] * (X1 - X0), method=method,
                             gain=np.array([500.0, 500.0, 500.0, 100.0]))
    assert errs.max() < bound
    assert errs[-1] < STEADY_STATE
    if method == "inverse":
        assert errs.max() > 1e-8  # the discrete loop does lag: the bound is not vacuous


def test_solve_ik_pinv_dls_transpose_converge_on_redundant_arm() -> None:
    """Regulation of the 3R tip to a point: pinv (Gauss-Newton), DLS and transpose all converge."""
    arm = kin.planar_dh((0.5, 0.5, 0.5))

    def task(q: np.ndarray) -> np.ndarray:
        return arm.position(q)[:2]

    def jac(q: np.ndarray) -> np.ndarray:
        return arm.jacobian(q)[:2]

    target = np.array([0.6, 0.7])
    q0 = np.array([0.1, 0.5, 0.5])
    for method, gain, dt, iters in (("pinv", 1.0, 1.0, 50), ("dls", 1.0, 1.0, 200), ("transpose", 20.0, 0.01, 5000)):
        res = kin.solve_ik(task, jac, q0, target, method=method, gain=gain, dt=dt, damping=0.05, tol=1e-9,
                           max_iter=iters)
        assert res.converged, (method, res.error_norm)
        assert np.linalg.norm(task(res.q) - target) < 1e-9
    with pytest.raises(ValueError, match="square"):
        kin.clik_velocity(np.ones((2, 3)), np.zeros(2), np.zeros(2), 1.0, "inverse")


def test_scara_urdf_matches_dh_table_and_ik() -> None:
    """config/robots/scara.urdf (a1 = a2 = 1 m, column 1 m, joint 3 starting 0.4 m lower) is the DH SCARA of
    003 (S2.3) raised by 0.6 m: same wrist pose up to that offset, same geometric Jacobian, and the analytic
    IK recovers the joints from the URDF's wrist pose."""
    model = RobotModel.from_robot("scara")
    table = kin.scara_dh(1.0, 1.0)
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = np.array([rng.uniform(-2.5, 2.5), rng.uniform(0.1, 2.5), rng.uniform(0.0, 0.4), rng.uniform(-3, 3)])
        T = model.fk(q, "link4")
        assert np.allclose(T, kin.trans_z(0.6) @ table.fk(q), atol=MODEL_TOL)
        assert np.allclose(model.jacobian(q, "link4"), table.jacobian(q), atol=MODEL_TOL)
        sol = kin.ik_scara(T[:3, 3] - [0.0, 0.0, 0.6], math.atan2(T[1, 0], T[0, 0]), 1.0, 1.0)
        assert np.allclose(kin.wrap_angle(sol - q), 0.0, atol=1e-9)
