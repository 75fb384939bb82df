"""Visual servoing laws: image-based (IBVS) and position-based (PBVS), resolved velocity and PD + gravity.

All camera twists are [v; omega] of the camera expressed in its optical frame.

* IBVS, resolved velocity (002 eq. (171) with f_dot_d = 0, u_0 = 0): with e = s - s*,
  v_c = -lambda L^+ e, where L is the interaction matrix at the current features and depths
  (``current``), at the desired ones (``desired``: e then decays as e(0) exp(-lambda t) while L(s)
  stays close to L(s*)), or their mean (``mean``). Through the arm: qd = -lambda J^+ e with the
  image Jacobian J = L J_c(q) (002 eq. (170)).
* PBVS, resolved velocity: with the current pose of the camera in the desired camera frame
  T_{c*,c} = (R, t) and theta u the axis-angle of R, v_c = -lambda R^T t, omega_c = -lambda theta u;
  then t_dot = -lambda t and the camera's origin moves along the straight line to its goal.
* PD + gravity for a torque-controlled arm (003 Problems 10.6-10.7): tau = g(q) + J^T (K_p e - K_d J qd)
  with e = s* - s and J the image Jacobian (IBVS), or e = x_d - x and J the analytic Jacobian of the
  pose (PBVS).

References:
    002 §19.2, eqs. (169)-(173); 003 Problems 10.6-10.8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rc2_vision.interaction import points_matrix, skew

FloatArray = NDArray[np.float64]

IBVS_MODES = ("current", "desired", "mean")


def rotation_log(R: ArrayLike) -> FloatArray:
    """Axis-angle theta u of a rotation matrix (theta in [0, pi])."""
    M = np.asarray(R, dtype=float)
    c = float(np.clip(0.5 * (np.trace(M) - 1.0), -1.0, 1.0))
    theta = math.acos(c)
    w = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    if theta < 1e-9:
        return 0.5 * w
    if math.pi - theta < 1e-6:  # near pi: axis from the symmetric part
        B = 0.5 * (M + np.eye(3))
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        k = int(np.argmax(axis))
        axis = B[:, k] / max(math.sqrt(B[k, k]), 1e-300)
        return theta * axis / np.linalg.norm(axis)
    out: FloatArray = theta / (2.0 * math.sin(theta)) * w
    return out


def rotation_exp(w: ArrayLike) -> FloatArray:
    """Rotation matrix of the axis-angle vector ``w`` (Rodrigues)."""
    v = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(v))
    K = skew(v)
    if th < 1e-12:
        return np.eye(3) + K
    out: FloatArray = np.eye(3) + math.sin(th) / th * K + (1.0 - math.cos(th)) / th ** 2 * (K @ K)
    return out


def integrate_pose(T_world_cam: ArrayLike, twist_cam: ArrayLike, dt: float) -> FloatArray:
    """Move a free-flying camera by the body twist [v; omega] (camera axes) held for ``dt`` [s].

    Exact for a constant body twist over dt (the SE(3) exponential), so a kinematic closed loop is
    limited only by the law's sampling, not by the integrator.
    """
    T = np.asarray(T_world_cam, dtype=float)
    xi = np.asarray(twist_cam, dtype=float) * dt
    v, w = xi[:3], xi[3:]
    th = float(np.linalg.norm(w))
    K = skew(w)
    if th < 1e-12:
        V = np.eye(3) + 0.5 * K
    else:
        V = np.eye(3) + (1.0 - math.cos(th)) / th ** 2 * K + (th - math.sin(th)) / th ** 3 * (K @ K)
    dT = np.eye(4)
    dT[:3, :3] = rotation_exp(w)
    dT[:3, 3] = V @ v
    out: FloatArray = T @ dT
    return out


@dataclass(frozen=True)
class IBVS:
    """Resolved-velocity image-based visual servoing on point features (normalised coordinates).

    Attributes:
        gain: lambda [1/s].
        mode: where L is evaluated: ``current``, ``desired`` or ``mean``.
    """

    gain: float = 1.0
    mode: str = "desired"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"IBVS gain {self.gain} must be > 0")
        if self.mode not in IBVS_MODES:
            raise ValueError(f"IBVS mode {self.mode!r} is not one of {list(IBVS_MODES)}")

    def interaction(self, s: ArrayLike, Z: ArrayLike, s_star: ArrayLike, Z_star: ArrayLike) -> FloatArray:
        """The interaction matrix the law uses ((2N)x6)."""
        sc = np.asarray(s, dtype=float).reshape(-1, 2)
        sd = np.asarray(s_star, dtype=float).reshape(-1, 2)
        if sc.shape != sd.shape:
            raise ValueError(f"feature sizes differ: {sc.size} measured, {sd.size} desired")
        if self.mode == "current":
            return points_matrix(sc, Z)
        if self.mode == "desired":
            return points_matrix(sd, Z_star)
        out: FloatArray = 0.5 * (points_matrix(sc, Z) + points_matrix(sd, Z_star))
        return out

    def error(self, s: ArrayLike, s_star: ArrayLike) -> FloatArray:
        """e = s - s*."""
        out: FloatArray = np.asarray(s, dtype=float).reshape(-1) - np.asarray(s_star, dtype=float).reshape(-1)
        return out

    def camera_twist(self, s: ArrayLike, Z: ArrayLike, s_star: ArrayLike, Z_star: ArrayLike) -> FloatArray:
        """v_c = -lambda L^+ (s - s*) (6,)."""
        L = self.interaction(s, Z, s_star, Z_star)
        out: FloatArray = -self.gain * (np.linalg.pinv(L) @ self.error(s, s_star))
        return out

    def joint_velocity(self, s: ArrayLike, Z: ArrayLike, s_star: ArrayLike, Z_star: ArrayLike,
                       J_camera: ArrayLike) -> FloatArray:
        """qd = -lambda (L J_c)^+ (s - s*) through the image Jacobian (002 eqs. (170)-(171))."""
        J = self.interaction(s, Z, s_star, Z_star) @ np.asarray(J_camera, dtype=float)
        out: FloatArray = -self.gain * (np.linalg.pinv(J) @ self.error(s, s_star))
        return out


def pbvs_error(T_cam_obj: ArrayLike, T_camstar_obj: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(t, theta u) of T_{c*,c} = T_{c*,o} T_{c,o}^-1, the current camera pose in the desired camera frame."""
    T = np.asarray(T_camstar_obj, dtype=float) @ np.linalg.inv(np.asarray(T_cam_obj, dtype=float))
    return T[:3, 3].copy(), rotation_log(T[:3, :3])


@dataclass(frozen=True)
class PBVS:
    """Resolved-velocity position-based visual servoing from the estimated object pose.

    Attributes:
        gain: lambda [1/s].
    """

    gain: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"PBVS gain {self.gain} must be > 0")

    def camera_twist(self, T_cam_obj: ArrayLike, T_camstar_obj: ArrayLike) -> FloatArray:
        """[v; omega] = [-lambda R^T t; -lambda theta u] (6,), camera axes."""
        T = np.asarray(T_camstar_obj, dtype=float) @ np.linalg.inv(np.asarray(T_cam_obj, dtype=float))
        t, tu = T[:3, 3], rotation_log(T[:3, :3])
        return np.concatenate([-self.gain * (T[:3, :3].T @ t), -self.gain * tu])

    def joint_velocity(self, T_cam_obj: ArrayLike, T_camstar_obj: ArrayLike, J_camera: ArrayLike) -> FloatArray:
        """qd = J_c^+ v_c."""
        out: FloatArray = np.linalg.pinv(np.asarray(J_camera, dtype=float)) @ self.camera_twist(T_cam_obj,
                                                                                                T_camstar_obj)
        return out


@dataclass(frozen=True)
class PDGravity:
    """tau = g(q) + J^T (K_p e - K_d J qd): PD + gravity compensation on a visual error (003 P10.6-10.7).

    ``e`` is s* - s (IBVS, J the image Jacobian L J_c) or x_d - x (PBVS, J the pose's analytic
    Jacobian); the Lyapunov argument of 003 needs J of full rank at the goal.

    Attributes:
        kp, kd: gains on the feature/pose error and on its rate: scalars, or one weight per error
            component (diagonal K_p, K_d; still positive definite, so the Lyapunov argument
            V = 1/2 qd^T M qd + 1/2 e^T K_p e, V_dot = -qd^T J^T K_d J qd holds unchanged). PBVS on an arm with
            heavy links and a light wrist needs them: a rotation gain small enough for the wrist and a
            translation gain large enough for the links.
    """

    kp: float | tuple[float, ...]
    kd: float | tuple[float, ...]

    def __post_init__(self) -> None:
        for name, k in (("kp", self.kp), ("kd", self.kd)):
            v = np.atleast_1d(np.asarray(k, dtype=float))
            if v.size == 0 or not (np.all(v > 0) and np.all(np.isfinite(v))):
                raise ValueError(f"PD gain {name}={k} must be finite and > 0")

    def torque(self, e: ArrayLike, J: ArrayLike, qd: ArrayLike, g: ArrayLike) -> FloatArray:
        """Joint torques (n,)."""
        Jm = np.asarray(J, dtype=float)
        kp, kd = np.asarray(self.kp, dtype=float), np.asarray(self.kd, dtype=float)
        for name, k in (("kp", kp), ("kd", kd)):
            if k.ndim and k.size != Jm.shape[0]:
                raise ValueError(f"PD gain {name}: {k.size} weights for an error of {Jm.shape[0]} components")
        out: FloatArray = np.asarray(g, dtype=float) + Jm.T @ (
            kp * np.asarray(e, dtype=float) - kd * (Jm @ np.asarray(qd, dtype=float)))
        return out


def converged(e: ArrayLike, threshold: float = 5e-5) -> bool:
    """The usual stop of a servo loop: ||e||^2 < threshold."""
    v = np.asarray(e, dtype=float)
    return float(v @ v) < threshold


def task_sequencing(J1: ArrayLike, e1: ArrayLike, k1: float, J2: ArrayLike, e2: ArrayLike, k2: float) -> FloatArray:
    """Two prioritised visual tasks (002 §19.2.1, eqs. (172)-(173)).

    u = J1^# k1 e1 + (I - J1^# J1) J2^T k2 e2, with e_i = s_i* - s_i and s_i_dot = J_i u: the first task
    is regulated (e1_dot = -k1 e1 when J1 has full row rank) and the second only through motions that
    leave the first unchanged, along its gradient (so ||e2|| never grows through the second term).

    Args:
        J1, J2: task Jacobians (m1 x n, m2 x n) (interaction matrices, or image Jacobians L J_c(q)).
        e1, e2: task errors s* - s.
        k1, k2: gains > 0.
    """
    A = np.asarray(J1, dtype=float)
    B = np.asarray(J2, dtype=float)
    if not (k1 > 0 and k2 > 0):
        raise ValueError(f"gains must be > 0, got k1={k1}, k2={k2}")
    A_pinv = np.linalg.pinv(A)
    N1 = np.eye(A.shape[1]) - A_pinv @ A
    out: FloatArray = A_pinv @ (k1 * np.asarray(e1, dtype=float)) + N1 @ (B.T @ (k2 * np.asarray(e2, dtype=float)))
    return out
