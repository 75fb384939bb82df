"""Visual servoing laws in pure closed loops (002 §19.2, 003 Problems 10.6-10.8).

* A free-flying kinematic camera (exact SE(3) integration of the commanded body twist) with IBVS
  (L at the desired features: e(t) = e(0) exp(-lambda t) in the linear regime) and PBVS (the
  camera's origin moves on the straight line to its goal).
* The SCARA arm of 003 (eye-in-hand on ``tool``): resolved-velocity IBVS through the image Jacobian
  J = L J_c(q) on a kinematic arm, and IBVS / PBVS with PD + gravity compensation on the arm's
  dynamics (Pinocchio forward dynamics), from the manual's start x_c(0) = [1, 1, 0.5, pi/4] to the
  desired relative pose x_d,o = [-0.1, 0.1, 0.6, -pi/3].

Every loop stops at ||e||^2 < 5e-5 (normalised image units; ViSP's usual stop).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_sim.camera import pose_matrix
from rc2_vision.camera_model import pose4, project_normalized, transform_points
from rc2_vision.control import IBVS, PBVS, PDGravity, converged, integrate_pose, pbvs_error, task_sequencing
from rc2_vision.interaction import (
    camera_jacobian,
    centroid_area_features,
    centroid_area_matrix,
    image_jacobian,
    points_matrix,
)

STOP = 5e-5  # ||e||^2 threshold (ViSP)
# Issue 13's bound on the exponential decay of IBVS with L at the desired features; a 2 cm / 3 deg
# start keeps L(s) within a few % of L(s*), which is what the decay's deviation measures.
EXP_DECAY_REL = 0.10
# Issue 13's bound on the PBVS straight line; the law makes it exact up to the 1 ms sampling (~1e-6 m).
LINE_DEV_M = 1e-3

OBJ = np.array([[0.05, 0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0], [0.05, -0.05, 0.0]])
T_WORLD_OBJ = pose_matrix((0.0, 0.0, 0.0), (math.pi, 0.0, 0.0))  # object frame z down, facing a camera above
T_WORLD_CAMSTAR = pose_matrix((0.0, 0.0, 0.6), (0.0, 0.0, 0.0)) @ np.diag([1.0, -1.0, -1.0, 1.0])  # 0.6 m above


def _features(T_world_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    Pc = transform_points(np.linalg.inv(T_world_cam) @ T_WORLD_OBJ, OBJ)
    return project_normalized(Pc).reshape(-1), Pc[:, 2]


def _ibvs_free_flyer(T0: np.ndarray, law: IBVS, dt: float, t_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s_star, Z_star = _features(T_WORLD_CAMSTAR)
    T = T0.copy()
    ts, es = [], []
    for k in range(round(t_max / dt)):
        s, Z = _features(T)
        e = law.error(s, s_star)
        ts.append(k * dt)
        es.append(e)
        if converged(e, STOP):
            break
        T = integrate_pose(T, law.camera_twist(s, Z, s_star, Z_star), dt)
    return np.array(ts), np.array(es), T


def test_ibvs_with_L_at_the_desired_features_decays_exponentially() -> None:
    lam, dt = 1.0, 1e-3
    T0 = T_WORLD_CAMSTAR @ pose_matrix((0.02, -0.015, 0.02), (math.radians(2), math.radians(-2), math.radians(3)))
    ts, es, T_end = _ibvs_free_flyer(T0, IBVS(gain=lam, mode="desired"), dt, 20.0)
    assert converged(es[-1], STOP), "did not reach ||e||^2 < 5e-5"
    ideal = es[0][None, :] * np.exp(-lam * ts)[:, None]
    dev = np.linalg.norm(es - ideal, axis=1) / np.linalg.norm(ideal, axis=1)
    assert dev.max() < EXP_DECAY_REL
    # it stopped where ||e(0)|| exp(-lambda t)^2 crosses the threshold (within the 10 % band)
    t_ideal = math.log(float(es[0] @ es[0]) / STOP) / (2 * lam)
    assert ts[-1] == pytest.approx(t_ideal, rel=EXP_DECAY_REL)
    assert np.linalg.norm(T_end[:3, 3] - T_WORLD_CAMSTAR[:3, 3]) < 0.01  # ~||e|| Z: the residual at the stop


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_ibvs_converges_from_a_large_displacement_in_every_mode(mode: str) -> None:
    T0 = T_WORLD_CAMSTAR @ pose_matrix((0.1, -0.08, -0.2), (math.radians(10), math.radians(-8), math.radians(40)))
    ts, es, _ = _ibvs_free_flyer(T0, IBVS(gain=2.0, mode=mode), 5e-3, 20.0)
    assert converged(es[-1], STOP), f"{mode}: ||e||^2 = {float(es[-1] @ es[-1])} after {ts[-1]} s"


def test_pbvs_moves_the_camera_along_a_straight_line() -> None:
    lam, dt = 1.0, 1e-3
    law = PBVS(gain=lam)
    T_cstar_o = np.linalg.inv(T_WORLD_CAMSTAR) @ T_WORLD_OBJ
    T = T_WORLD_CAMSTAR @ pose_matrix((0.25, -0.15, -0.2), (math.radians(25), math.radians(-15), math.radians(70)))
    start = T[:3, 3].copy()
    goal = T_WORLD_CAMSTAR[:3, 3]
    path = [start]
    for _ in range(20000):
        T_c_o = np.linalg.inv(T) @ T_WORLD_OBJ
        t, tu = pbvs_error(T_c_o, T_cstar_o)
        if converged(np.concatenate([t, tu]), STOP):
            break
        T = integrate_pose(T, law.camera_twist(T_c_o, T_cstar_o), dt)
        path.append(T[:3, 3].copy())
    assert converged(np.concatenate([t, tu]), STOP)
    P = np.array(path)
    d = (goal - start) / np.linalg.norm(goal - start)
    rel = P - start
    deviation = np.linalg.norm(rel - np.outer(rel @ d, d), axis=1)
    assert deviation.max() < LINE_DEV_M
    assert np.all(np.diff(rel @ d) > 0)  # monotone along the line


# --- the SCARA arm of 003 ---------------------------------------------------------------------------

SCARA = RobotModel.from_robot("scara")
X_C0 = np.array([1.0, 1.0, 0.5, math.pi / 4])  # 003 P10.6: initial camera pose [x, y, z, alpha]
X_DO = np.array([-0.1, 0.1, 0.6, -math.pi / 3])  # desired pose of the object in the camera frame
X_CSTAR = np.array([1.3, 1.25, 0.3, math.pi / 2])  # camera goal chosen here; the object is placed to match
SQUARE = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.1, 0.0], [0.0, 0.1, 0.0]])


def _camera_pose4(x: np.ndarray) -> np.ndarray:
    """World pose of the tool (= camera) frame of camera pose [x, y, z, alpha]: z down, yaw alpha."""
    return pose4(x) @ np.diag([1.0, -1.0, -1.0, 1.0])


T_WO_SCARA = _camera_pose4(X_CSTAR) @ pose4(X_DO)


def _scara_ik(x: np.ndarray) -> np.ndarray:
    """q of the camera pose [x, y, z, alpha] (a1 = a2 = 1 m, elbow q2 > 0; tool z = 0.5 + q3)."""
    c2 = (x[0] ** 2 + x[1] ** 2 - 2.0) / 2.0
    q2 = math.acos(c2)
    q1 = math.atan2(x[1], x[0]) - math.atan2(math.sin(q2), 1.0 + c2)
    # the tool's x axis: yaw q1 + q2 + q4 about world z, then the z-down flip (pi about x)
    return np.array([q1, q2, x[2] - 0.5, x[3] - q1 - q2])


def _scara_features(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    T_wc = SCARA.fk(q, "tool")
    Pc = transform_points(np.linalg.inv(T_wc) @ T_WO_SCARA, SQUARE)
    Jc = camera_jacobian(SCARA.jacobian(q, "tool"), T_wc, np.eye(4))
    return project_normalized(Pc).reshape(-1), Pc[:, 2], Jc


def test_scara_ik_puts_the_camera_at_the_manuals_start() -> None:
    T = SCARA.fk(_scara_ik(X_C0), "tool")
    np.testing.assert_allclose(T, _camera_pose4(X_C0), atol=1e-12)


def test_scara_resolved_velocity_ibvs_through_the_image_jacobian() -> None:
    """qd = -lambda (L J_c)^+ e on the kinematic arm reaches x_d,o (003 P10.8, resolved velocity)."""
    law = IBVS(gain=2.0, mode="mean")
    q = _scara_ik(X_C0)
    s_star, Z_star, _ = _scara_features(_scara_ik(X_CSTAR))
    dt = 4e-3  # 003: controller sampled at 4 ms
    for _ in range(3000):
        s, Z, Jc = _scara_features(q)
        if converged(s - s_star, STOP):
            break
        q = q + dt * law.joint_velocity(s, Z, s_star, Z_star, Jc)
    assert converged(s - s_star, STOP)
    x_do = pose4_of(np.linalg.inv(SCARA.fk(q, "tool")) @ T_WO_SCARA)
    np.testing.assert_allclose(x_do, X_DO, atol=0.01)  # ||e|| < 7e-3 at the stop: ~4 mm at Z = 0.6 m


def pose4_of(T: np.ndarray) -> np.ndarray:
    return np.array([T[0, 3], T[1, 3], T[2, 3], math.atan2(T[1, 0], T[0, 0])])


def _simulate_pd(kind: str, t_max: float) -> tuple[np.ndarray, float]:
    """PD + gravity on the SCARA dynamics; returns q and the final ||s - s*||^2.

    The law acts in continuous time, as in 003 (arm and law simulated as a continuous system). The
    light wrist makes the closed loop stiff (eigenvalues of M^-1 K_d J^T J from ~1e-2 to ~1e5 1/s),
    so the damping term is integrated implicitly: (M + dt K_d J^T J) (qd' - qd) = dt M qdd(q, qd, tau),
    qdd from Pinocchio's forward dynamics with tau = law.torque(...) at qd; then q' = q + dt qd'.
    """
    q, qd = _scara_ik(X_C0), np.zeros(4)
    s_star, _Zs, _ = _scara_features(_scara_ik(X_CSTAR))
    dt = 1e-3
    e2 = math.inf
    law = PDGravity(kp=1e4, kd=3e3)
    for _ in range(round(t_max / dt)):
        s, Z, Jc = _scara_features(q)
        e2 = float((s - s_star) @ (s - s_star))
        if e2 < STOP and float(qd @ qd) < 1e-6:
            break
        if kind == "ibvs":
            J = image_jacobian(points_matrix(s.reshape(-1, 2), Z), Jc)
            e = s_star - s
        else:  # PBVS: pose x_c,o of the object in the camera; its analytic Jacobian over q by differences
            x_co = pose4_of(np.linalg.inv(SCARA.fk(q, "tool")) @ T_WO_SCARA)
            J = np.column_stack([(pose4_of(np.linalg.inv(SCARA.fk(q + 1e-6 * d, "tool")) @ T_WO_SCARA)
                                  - pose4_of(np.linalg.inv(SCARA.fk(q - 1e-6 * d, "tool")) @ T_WO_SCARA)) / 2e-6
                                 for d in np.eye(4)])
            e = X_DO - x_co
        tau = law.torque(e, J, qd, SCARA.gravity(q))
        M = SCARA.inertia(q)
        qd = qd + np.linalg.solve(M + dt * law.kd * (J.T @ J), dt * (M @ SCARA.forward_dynamics(q, qd, tau)))
        q = q + dt * qd
    return q, e2


@pytest.mark.parametrize("kind", ["ibvs", "pbvs"])
def test_scara_pd_plus_gravity_visual_servoing_003_p10_6_p10_7(kind: str) -> None:
    q, e2 = _simulate_pd(kind, 6.0)
    assert e2 < STOP
    x_do = pose4_of(np.linalg.inv(SCARA.fk(q, "tool")) @ T_WO_SCARA)
    np.testing.assert_allclose(x_do, X_DO, atol=0.01)


def test_task_sequencing_regulates_the_centroid_first_002_eqs_172_173() -> None:
    """Task 1: the points' centroid; task 2: all points in the null space of task 1 (free-flying camera).

    Oracles: e1_dot = -k1 e1 exactly (J1 has full row rank), so e1(t) = e1(0) exp(-k1 t); the null-space
    term does not move task 1 (J1 N1 = 0); and task 2 still converges.
    """
    k1, k2, dt = 2.0, 20.0, 2e-3
    s_star, _Z_star = _features(T_WORLD_CAMSTAR)
    T = T_WORLD_CAMSTAR @ pose_matrix((0.06, -0.04, -0.05), (math.radians(4), math.radians(-3), math.radians(15)))
    e1s, ts = [], []
    for k in range(2500):  # 5 s
        s, Z = _features(T)
        xy = s.reshape(-1, 2)
        J1 = centroid_area_matrix(xy, Z)[:2]
        e1 = centroid_area_features(s_star.reshape(-1, 2))[:2] - centroid_area_features(xy)[:2]
        J2 = points_matrix(xy, Z)
        e2 = s_star - s
        e1s.append(e1)
        ts.append(k * dt)
        u = task_sequencing(J1, e1, k1, J2, e2, k2)
        N1_part = u - np.linalg.pinv(J1) @ (k1 * e1)
        assert np.abs(J1 @ N1_part).max() < 1e-12  # the second task never moves the first
        T = integrate_pose(T, u, dt)
    e1s_a = np.array(e1s)
    t = np.array(ts)
    ideal = e1s_a[0] * np.exp(-k1 * t)[:, None]
    # exact in continuous time; the 2 ms step of the law (held twist) leaves O(k1 dt) = 0.4 % per time constant
    assert np.abs(e1s_a - ideal).max() < 0.01 * np.abs(e1s_a[0]).max()
    assert converged(s_star - _features(T)[0], STOP)
