"""Kinematics: forward kinematics (URDF model or DH table), Jacobians, CLIK and analytic IK.

Two sources of forward kinematics:

* the robot's URDF through :class:`rc2_control.model.RobotModel` (any object with ``fk``,
  ``jacobian`` and ``jacobian_dot_qd``, see :class:`KinematicModel`), wrapped here for the
  planar arms by :func:`planar_pose` / :func:`planar_jacobian`;
* a Denavit-Hartenberg table (:class:`DHTable`), standard (Siciliano) or modified (Craig, the
  table of 001 Task 1.1) convention, which is what calibration (002 §1) perturbs.

A DH row is a chain of four elementary transforms. Standard: ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``;
modified: ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``. A revolute joint adds q to theta, a prismatic one
adds q to d, a fixed row (joint type ``"F"``, e.g. the "E" row of 001's table) has no variable.
Walking that chain gives, from one place, the pose, the geometric Jacobian, J̇·q̇ and the
calibration regressor (``rc2_control.calibration``).

Planar arms of rc2 move in the world x-z plane with joint axes along world -y
(``docs/architecture.md``): the course's planar (x, y, phi) is world (x, z) and the rotation about
-y. A DH table of a planar arm is written in the course's plane (z_0 is the course's z axis).

References:
    003 ch. 2 (DH transform (2.52), planar arm (2.91)-(2.92), SCARA solution (S2.3)) and ch. 3
    (geometric and analytical Jacobians, e.g. (S3.2)-(S3.3); CLIK with Jacobian inverse (3.70) and
    transpose (3.76), Problem 3.22; the damped least-squares inverse J^T (J J^T + k² I)^{-1});
    001 Task 1.1 (modified DH table of the 2R arm) and eqs. (29)-(31).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from rc2_control import orientation

Array = NDArray[np.float64]
Convention = Literal["standard", "modified"]

# Elementary operations of a DH row, in the order they are applied, with the parameter they use.
_ROW_OPS: dict[str, tuple[tuple[str, str], ...]] = {
    "standard": (("Rz", "theta"), ("Tz", "d"), ("Tx", "a"), ("Rx", "alpha")),
    "modified": (("Rx", "alpha"), ("Tx", "a"), ("Rz", "theta"), ("Tz", "d")),
}
PARAMETER_ORDER = ("alpha", "a", "d", "theta")  # order of the stacked parameter vector, 002 eq. (2)


def _as_vec(x: Sequence[float] | Array, name: str, n: int | None = None) -> Array:
    v = np.asarray(x, dtype=float).reshape(-1)
    if n is not None and v.shape[0] != n:
        raise ValueError(f"{name} must have {n} elements, got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} contains NaN or inf")
    return v


def rot_x(angle: float) -> Array:
    """Homogeneous rotation about x by ``angle`` [rad] (4x4)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_z(angle: float) -> Array:
    """Homogeneous rotation about z by ``angle`` [rad] (4x4)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1]])


def trans_x(dist: float) -> Array:
    """Homogeneous translation along x by ``dist`` [m] (4x4)."""
    T = np.eye(4)
    T[0, 3] = dist
    return T


def trans_z(dist: float) -> Array:
    """Homogeneous translation along z by ``dist`` [m] (4x4)."""
    T = np.eye(4)
    T[2, 3] = dist
    return T


_ELEMENTARY: dict[str, Callable[[float], Array]] = {"Rx": rot_x, "Rz": rot_z, "Tx": trans_x, "Tz": trans_z}


@dataclass(frozen=True)
class ChainOp:
    """One elementary transform of a DH chain, located in the world (base) frame.

    Attributes:
        kind: ``"Rx" | "Rz" | "Tx" | "Tz"``.
        row: DH row index.
        parameter: ``"alpha" | "a" | "d" | "theta"``.
        joint: index of the joint variable acting through this op, or -1.
        axis: unit axis of the op in the base frame (3,).
        origin: point on that axis in the base frame (3,) [m].
    """

    kind: str
    row: int
    parameter: str
    joint: int
    axis: Array
    origin: Array

    @property
    def rotational(self) -> bool:
        return self.kind[0] == "R"


@dataclass(frozen=True)
class DHTable:
    """A Denavit-Hartenberg table (one row per link/frame).

    Attributes:
        a: link lengths a_i [m] (Craig's a_{i-1} in the modified convention).
        alpha: link twists alpha_i [rad].
        d: link offsets d_i [m] (for a prismatic joint: offset added to q_i).
        theta: joint angles theta_i [rad] (for a revolute joint: offset added to q_i).
        joint_types: one letter per row, ``R`` revolute, ``P`` prismatic, ``F`` fixed (no joint
            variable; e.g. the end-effector row "E" of 001's table). Empty means all revolute.
        convention: ``"standard"`` (Siciliano, 003 eq. (2.52)) or ``"modified"`` (Craig, 001 Task 1.1).

    References:
        003 eq. (2.52); 001 Task 1.1 (modified table); 002 §22.3 (DH frames).
    """

    a: tuple[float, ...]
    alpha: tuple[float, ...]
    d: tuple[float, ...]
    theta: tuple[float, ...]
    joint_types: str = ""
    convention: Convention = "standard"
    _types: str = field(init=False, repr=False, compare=False, default="")

    def __post_init__(self) -> None:
        n = len(self.a)
        if not (len(self.alpha) == len(self.d) == len(self.theta) == n) or n == 0:
            raise ValueError("DH table: a, alpha, d, theta must be non-empty and of equal length")
        types = self.joint_types or "R" * n
        if len(types) != n or any(c not in "RPF" for c in types):
            raise ValueError(f"DH table: joint_types must be {n} letters from R, P, F, got {self.joint_types!r}")
        if self.convention not in _ROW_OPS:
            raise ValueError(f"DH table: convention must be 'standard' or 'modified', got {self.convention!r}")
        values = np.array([self.a, self.alpha, self.d, self.theta], dtype=float)
        if not np.all(np.isfinite(values)):
            raise ValueError("DH table: parameters must be finite")
        object.__setattr__(self, "_types", types)

    # --- shape -----------------------------------------------------------------------------------

    @property
    def n_rows(self) -> int:
        return len(self.a)

    @property
    def types(self) -> str:
        """Joint type letter of every row (``R``/``P``/``F``)."""
        return self._types

    @property
    def n_joints(self) -> int:
        """Number of joint variables (rows that are not fixed)."""
        return sum(1 for c in self._types if c != "F")

    # --- parameters (002 eq. (2)) ---------------------------------------------------------------

    def parameters(self) -> Array:
        """Stacked parameter vector psi = [alpha; a; d; theta] (4 n_rows,), 002 eq. (2)."""
        return np.concatenate([np.asarray(getattr(self, p), dtype=float) for p in PARAMETER_ORDER])

    def with_parameters(self, psi: Sequence[float] | Array) -> DHTable:
        """A copy with the stacked parameters ``psi`` (order of :meth:`parameters`)."""
        v = _as_vec(psi, "psi", 4 * self.n_rows)
        n = self.n_rows
        parts = {p: tuple(float(x) for x in v[k * n:(k + 1) * n]) for k, p in enumerate(PARAMETER_ORDER)}
        return DHTable(a=parts["a"], alpha=parts["alpha"], d=parts["d"], theta=parts["theta"],
                       joint_types=self.joint_types, convention=self.convention)

    @staticmethod
    def parameter_index(parameter: str, row: int, n_rows: int) -> int:
        """Index of ``parameter`` of ``row`` in the stacked vector of :meth:`parameters`."""
        return PARAMETER_ORDER.index(parameter) * n_rows + row

    # --- chain walk -------------------------------------------------------------------------------

    def walk(self, q: Sequence[float] | Array) -> tuple[list[ChainOp], list[Array]]:
        """Walk the chain at configuration ``q``.

        Args:
            q: joint variables (n_joints,) [rad or m].

        Returns:
            ``(ops, frames)``: every elementary op located in the base frame (4 per row, in order),
            and the frames T_0_i (n_rows + 1 homogeneous 4x4, T_0_0 = identity).
        """
        qv = _as_vec(q, "q", self.n_joints)
        ops: list[ChainOp] = []
        frames = [np.eye(4)]
        T = np.eye(4)
        j = 0
        for i in range(self.n_rows):
            kind_of_joint = self._types[i]
            joint_param = {"R": "theta", "P": "d"}.get(kind_of_joint, "")
            joint_index = j if joint_param else -1
            for kind, pname in _ROW_OPS[self.convention]:
                value = float(getattr(self, pname)[i])
                acting = -1
                if pname == joint_param:
                    value += float(qv[j])
                    acting = joint_index
                axis = T[:3, 0].copy() if kind[1] == "x" else T[:3, 2].copy()
                ops.append(ChainOp(kind, i, pname, acting, axis, T[:3, 3].copy()))
                T = T @ _ELEMENTARY[kind](value)
            if joint_param:
                j += 1
            frames.append(T.copy())
        return ops, frames

    def fk(self, q: Sequence[float] | Array) -> Array:
        """Pose of the last frame T_0_n (4x4) at ``q`` (product of the row transforms, 003 (2.52))."""
        return self.walk(q)[1][-1]

    def frames(self, q: Sequence[float] | Array) -> list[Array]:
        """All frames T_0_i, i = 0..n_rows (list of 4x4)."""
        return self.walk(q)[1]

    def position(self, q: Sequence[float] | Array) -> Array:
        """Origin of the last frame in the base frame (3,) [m]."""
        return self.fk(q)[:3, 3].copy()

    def jacobian(self, q: Sequence[float] | Array) -> Array:
        """Geometric Jacobian of the last frame (6 x n_joints), linear rows first, base-frame axes.

        References:
            003 ch. 3 (as in (S3.2)): column [z × (p_e − p); z] for a revolute joint, [z; 0] for a
            prismatic one.
        """
        ops, frames = self.walk(q)
        p_e = frames[-1][:3, 3]
        J = np.zeros((6, self.n_joints))
        for op in ops:
            if op.joint < 0:
                continue
            if op.rotational:
                J[:3, op.joint] = np.cross(op.axis, p_e - op.origin)
                J[3:, op.joint] = op.axis
            else:
                J[:3, op.joint] = op.axis
        return J

    def jacobian_dot_qd(self, q: Sequence[float] | Array, qd: Sequence[float] | Array) -> Array:
        """J̇(q, q̇) q̇ of the last frame (6,): the frame's acceleration when q̈ = 0.

        Exact (no finite differences): an axis z_j moves with the angular velocity produced by the
        joints before it, ż_j = ω_{<j} × z_j, its point o_j with ȯ_j = Σ_{k<j} (column k) q̇_k;
        differentiating the columns of 003 eq. (3.30) gives J̇.
        """
        qdv = _as_vec(qd, "qd", self.n_joints)
        ops, frames = self.walk(q)
        p_e = frames[-1][:3, 3]
        joint_ops = [op for op in ops if op.joint >= 0]
        J = self.jacobian(q)
        pd_e = J[:3] @ qdv
        out = np.zeros(6)
        for op in joint_ops:
            omega = np.zeros(3)
            o_dot = np.zeros(3)
            for prev in joint_ops[: op.joint]:
                if prev.rotational:
                    omega += prev.axis * qdv[prev.joint]
                    o_dot += np.cross(prev.axis, op.origin - prev.origin) * qdv[prev.joint]
                else:
                    o_dot += prev.axis * qdv[prev.joint]
            z_dot = np.cross(omega, op.axis)
            if op.rotational:
                col_lin = np.cross(z_dot, p_e - op.origin) + np.cross(op.axis, pd_e - o_dot)
                col_ang = z_dot
            else:
                col_lin, col_ang = z_dot, np.zeros(3)
            out[:3] += col_lin * qdv[op.joint]
            out[3:] += col_ang * qdv[op.joint]
        return out


# --- tables of the course's robots ------------------------------------------------------------------


def planar_dh(lengths: Sequence[float]) -> DHTable:
    """Standard DH table of an n-link planar arm: rows (a_i, 0, 0, theta_i); 003 eq. (2.91)-(2.92)."""
    n = len(lengths)
    return DHTable(a=tuple(float(x) for x in lengths), alpha=(0.0,) * n, d=(0.0,) * n, theta=(0.0,) * n)


def planar_2r_modified_dh(l1: float = 1.0, l2: float = 0.6) -> DHTable:
    """The modified DH table of 001 Task 1.1 (Fig. 2): rows 1, 2 revolute and the fixed row E.

    References:
        001 Task 1.1, Fig. 2 (L1 = 1.0, L2 = 0.6).
    """
    return DHTable(a=(0.0, l1, l2), alpha=(0.0, 0.0, 0.0), d=(0.0, 0.0, 0.0), theta=(0.0, 0.0, 0.0),
                   joint_types="RRF", convention="modified")


def scara_dh(a1: float, a2: float) -> DHTable:
    """DH table of the SCARA of 003 solution (S2.3): q = [theta1, theta2, d3, theta4].

    Rows (a, alpha, d, theta): (a1, 0, 0, θ1), (a2, 0, 0, θ2), (0, 0, d3, 0) prismatic,
    (0, 0, 0, θ4); the direct kinematics is 003 (S2.3).
    """
    return DHTable(a=(a1, a2, 0.0, 0.0), alpha=(0.0,) * 4, d=(0.0,) * 4, theta=(0.0,) * 4, joint_types="RRPR")


# --- URDF model (RobotModel) ------------------------------------------------------------------------


class KinematicModel(Protocol):
    """What this module needs from :class:`rc2_control.model.RobotModel`."""

    def fk(self, q: Array, frame: str | None = None) -> Array: ...

    def jacobian(self, q: Array, frame: str | None = None) -> Array: ...

    def jacobian_dot_qd(self, q: Array, qd: Array, frame: str | None = None) -> Array: ...


def planar_pose_from_transform(T_world_frame: Array) -> Array:
    """Course planar pose (x, y, phi) of a world frame of an arm in the world x-z plane.

    x = world x, y = world z, phi = angle of the frame's x axis from world +x towards +z (the
    rotation about world -y), in (-pi, pi].

    Args:
        T_world_frame: 4x4 homogeneous transform.

    Returns:
        (3,) [m, m, rad].
    """
    T = np.asarray(T_world_frame, dtype=float)
    return np.array([T[0, 3], T[2, 3], math.atan2(T[2, 0], T[0, 0])])


def planar_rows(J_world: Array) -> Array:
    """Planar rows (x, y, phi) of a world-aligned 6 x n Jacobian of an arm in the x-z plane.

    Rows: world vx, world vz, and −ω_y (the joint axes are −y, so phi̇ = −ω_y).
    """
    J = np.asarray(J_world, dtype=float)
    return np.vstack([J[0], J[2], -J[4]])


def planar_pose(model: KinematicModel, q: Sequence[float] | Array, frame: str | None = None) -> Array:
    """Course planar pose (x, y, phi) (3,) of ``frame`` (default: the end effector) from the URDF.

    References:
        001 eq. (29) for the 2R arm (x = L1 c1 + L2 c12, y = L1 s1 + L2 s12).
    """
    return planar_pose_from_transform(model.fk(np.asarray(q, dtype=float), frame))


def planar_jacobian(model: KinematicModel, q: Sequence[float] | Array, frame: str | None = None) -> Array:
    """Analytic planar Jacobian (3 x n) of (x, y, phi) from the URDF; first two rows are 001 eq. (31)."""
    return planar_rows(model.jacobian(np.asarray(q, dtype=float), frame))


def planar_jacobian_dot_qd(model: KinematicModel, q: Sequence[float] | Array, qd: Sequence[float] | Array,
                           frame: str | None = None) -> Array:
    """J̇ q̇ (3,) of the planar (x, y, phi) coordinates from the URDF."""
    acc = np.asarray(model.jacobian_dot_qd(np.asarray(q, dtype=float), np.asarray(qd, dtype=float), frame))
    return np.array([acc[0], acc[2], -acc[4]])


def planar_points(lengths: Sequence[float], q: Sequence[float] | Array) -> Array:
    """Joint origins and tip of a planar nR arm in the course plane ((n+1) x 2) [m].

    Row 0 is the base (0, 0), row i the origin of joint i+1, the last row the tip.
    """
    qv = _as_vec(q, "q", len(lengths))
    phi = np.cumsum(qv)
    pts = np.zeros((len(lengths) + 1, 2))
    for i, li in enumerate(lengths):
        pts[i + 1] = pts[i] + li * np.array([math.cos(phi[i]), math.sin(phi[i])])
    return pts


# --- Euler angles and analytical Jacobian (003 §3.6) -------------------------------------------------


def euler_zyz(R: Array) -> Array:
    """ZYZ Euler angles (phi, theta, psi), theta in [0, pi]; 003 (2.19)-(2.20).

    Right at the representation singularities theta = 0, pi (phi = 0 there, psi carries the rest);
    see :func:`rc2_control.orientation.euler_zyz`.
    """
    return orientation.euler_zyz(R)


def euler_rpy(R: Array) -> Array:
    """Roll-pitch-yaw angles (phi, theta, psi) with R = Rz(phi) Ry(theta) Rx(psi); 003 eq. (2.22).

    Right at pitch theta = ±pi/2 (phi = 0 there); see :func:`rc2_control.orientation.euler_rpy`.
    """
    return orientation.euler_rpy(R)


def euler_rate_matrix(angles: Sequence[float] | Array, convention: Literal["zyz", "rpy"] = "zyz") -> Array:
    """T(phi) with omega = T(phi) phi_dot (3x3).

    References:
        003 ch. 3 (ZYZ: T = [[0, −sφ, cφ sθ], [0, cφ, sφ sθ], [1, 0, cθ]]; RPY, derived in the solutions:
        T = [[0, −sφ, cφ cθ], [0, cφ, sφ cθ], [1, 0, −sθ]], det T = −cθ, singular for θ = ±π/2).
    """
    phi, theta, _ = _as_vec(angles, "angles", 3)
    c, s = math.cos(phi), math.sin(phi)
    if convention == "zyz":
        return np.array([[0.0, -s, c * math.sin(theta)], [0.0, c, s * math.sin(theta)], [1.0, 0.0, math.cos(theta)]])
    if convention == "rpy":
        return np.array([[0.0, -s, c * math.cos(theta)], [0.0, c, s * math.cos(theta)], [1.0, 0.0, -math.sin(theta)]])
    raise ValueError(f"convention must be 'zyz' or 'rpy', got {convention!r}")


def analytic_jacobian(J_geometric: Array, angles: Sequence[float] | Array,
                      convention: Literal["zyz", "rpy"] = "zyz") -> Array:
    """Analytical Jacobian J_A = T_A(phi)^{-1} J (6 x n) for the pose (p, phi).

    Raises:
        ValueError: at a representation singularity (det T(phi) = 0).

    References:
        003 ch. 3 (analytical Jacobian from the geometric one; representation singularities).
    """
    Tm = euler_rate_matrix(angles, convention)
    if abs(np.linalg.det(Tm)) < 1e-12:
        raise ValueError("representation singularity of the Euler angles: T(phi) is singular")
    J = np.asarray(J_geometric, dtype=float)
    out = J.copy()
    out[3:] = np.linalg.solve(Tm, J[3:])
    return out


def manipulability(J: Array) -> float:
    """Manipulability measure w = sqrt(det(J J^T)) = product of the singular values of J.

    References:
        002 §2.4.1 (objective H = sqrt(det(J J^T))); 003 (3.56).
    """
    s = np.linalg.svd(np.asarray(J, dtype=float), compute_uv=False)
    return float(np.prod(s))


# --- CLIK (003 §3.7) -------------------------------------------------------------------------------

ClikMethod = Literal["inverse", "pinv", "transpose", "dls"]


def clik_velocity(J: Array, error: Array, xd_dot: Array, gain: float | Sequence[float] | Array,
                  method: ClikMethod = "inverse", damping: float = 0.0) -> Array:
    """One closed-loop inverse kinematics velocity q̇ (n,).

    * ``inverse``: q̇ = J^{-1} (ẋ_d + K e), 003 eq. (3.70) (square J);
    * ``pinv``: q̇ = J^# (ẋ_d + K e) (redundant arms, 002 eq. (9));
    * ``transpose``: q̇ = J^T K e, 003 eq. (3.76) (no feed-forward; zero steady-state error for
      constant x_d);
    * ``dls``: q̇ = J^T (J J^T + k² I)^{-1} (ẋ_d + K e), 003 ch. 3 (damped least-squares inverse),
      002 eq. (11).

    Args:
        J: task Jacobian (m x n).
        error: task error e = x_d − x (m,).
        xd_dot: desired task velocity (m,).
        gain: K, scalar or per task component (m,) [1/s].
        method: see above.
        damping: k for ``dls`` [same units as J].
    """
    Jm = np.asarray(J, dtype=float)
    e = np.asarray(error, dtype=float)
    K = np.broadcast_to(np.asarray(gain, dtype=float), e.shape)
    v = np.asarray(xd_dot, dtype=float) + K * e
    if method == "inverse":
        if Jm.shape[0] != Jm.shape[1]:
            raise ValueError(f"method 'inverse' needs a square Jacobian, got {Jm.shape}")
        return np.asarray(np.linalg.solve(Jm, v), dtype=float)
    if method == "pinv":
        return np.asarray(np.linalg.pinv(Jm) @ v, dtype=float)
    if method == "transpose":
        return np.asarray(Jm.T @ (K * e), dtype=float)
    if method == "dls":
        m = Jm.shape[0]
        return np.asarray(Jm.T @ np.linalg.solve(Jm @ Jm.T + damping**2 * np.eye(m), v), dtype=float)
    raise ValueError(f"unknown CLIK method {method!r} (inverse, pinv, transpose, dls)")


@dataclass(frozen=True)
class IKResult:
    """Result of :func:`solve_ik`: q (n,), final error norm, iterations, converged flag."""

    q: Array
    error_norm: float
    iterations: int
    converged: bool


def solve_ik(task: Callable[[Array], Array], jacobian: Callable[[Array], Array], q0: Sequence[float] | Array,
             x_target: Sequence[float] | Array, *, method: ClikMethod = "pinv", gain: float = 1.0,
             dt: float = 1.0, damping: float = 0.0, tol: float = 1e-10, max_iter: int = 500,
             error: Callable[[Array, Array], Array] | None = None) -> IKResult:
    """Numerical IK by CLIK regulation to a constant target (ẋ_d = 0), Euler-integrated.

    With ``gain * dt = 1`` and ``method="pinv"`` this is the Gauss-Newton iteration.

    Args:
        task: q -> x (m,).
        jacobian: q -> J = ∂x/∂q (m x n).
        q0: initial guess (n,).
        x_target: target x_d (m,).
        error: (x_d, x) -> e; default x_d − x (give one that wraps angles when x holds angles).

    References:
        003 Problem 3.22 (CLIK algorithms (3.70) and (3.76)).
    """
    q = _as_vec(q0, "q0").copy()
    xt = _as_vec(x_target, "x_target")
    err_fn = error if error is not None else (lambda xd, x: xd - x)
    zero = np.zeros_like(xt)
    e = err_fn(xt, task(q))
    for it in range(max_iter):
        if float(np.linalg.norm(e)) < tol:
            return IKResult(q, float(np.linalg.norm(e)), it, True)
        q = q + dt * clik_velocity(jacobian(q), e, zero, gain, method, damping)
        e = err_fn(xt, task(q))
    norm = float(np.linalg.norm(e))
    return IKResult(q, norm, max_iter, norm < tol)


def clik_track(task: Callable[[Array], Array], jacobian: Callable[[Array], Array], q0: Sequence[float] | Array,
               times: Sequence[float] | Array, x_d: Callable[[float], Array], xd_dot: Callable[[float], Array], *,
               method: ClikMethod = "inverse", gain: float | Sequence[float] | Array = 500.0,
               damping: float = 0.0) -> tuple[Array, Array]:
    """Track x_d(t) with CLIK, forward-Euler integration on the grid ``times``.

    Returns:
        (q (N x n) [rad or m], task error norm (N,)).

    References:
        003 Problem 3.22 (K = diag{500, 500, 500, 100}, 1 ms Euler integration).
    """
    ts = _as_vec(times, "times")
    q = _as_vec(q0, "q0").copy()
    qs = np.zeros((ts.shape[0], q.shape[0]))
    errs = np.zeros(ts.shape[0])
    for k, t in enumerate(ts):
        e = x_d(float(t)) - task(q)
        qs[k], errs[k] = q, float(np.linalg.norm(e))
        if k + 1 < ts.shape[0]:
            q = q + (ts[k + 1] - t) * clik_velocity(jacobian(q), e, xd_dot(float(t)), gain, method, damping)
    return qs, errs


# --- analytic inverse kinematics --------------------------------------------------------------------


def ik_planar_2r(x: float, y: float, l1: float, l2: float, elbow: int = 1) -> Array:
    """Inverse kinematics of the 2R planar arm (q1, q2) [rad].

    Args:
        x, y: tip position in the arm's plane [m].
        l1, l2: link lengths [m].
        elbow: +1 for q2 in [0, pi] ("elbow down" for the course's figure), −1 for q2 in [−pi, 0].

    Raises:
        ValueError: the point is outside the annulus |l1 − l2| <= r <= l1 + l2.

    References:
        003 (2.91)-(2.92) and the SCARA solution after (S2.3): c2 = (x² + y² − a1² − a2²)/(2 a1 a2),
        s2 = ±sqrt(1 − c2²), q1 = Atan2(y, x) − Atan2(a2 s2, a1 + a2 c2) (the same as 003's
        s1, c1 formulas).
    """
    if elbow not in (1, -1):
        raise ValueError(f"elbow must be +1 or -1, got {elbow}")
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if c2 > 1.0 + 1e-12 or c2 < -1.0 - 1e-12:
        raise ValueError(f"point ({x:.4g}, {y:.4g}) is out of reach of the 2R arm (l1={l1}, l2={l2})")
    c2 = min(1.0, max(-1.0, c2))
    s2 = elbow * math.sqrt(1.0 - c2 * c2)
    q2 = math.atan2(s2, c2)
    q1 = math.atan2(y, x) - math.atan2(l2 * s2, l1 + l2 * c2)
    return np.array([_wrap(q1), q2])


def ik_planar_3r(x: float, y: float, phi: float, l1: float, l2: float, l3: float, elbow: int = 1) -> Array:
    """Inverse kinematics of the 3R planar arm for the pose (x, y, phi) [rad].

    The wrist point p_w = p − l3 (cos phi, sin phi) is solved with :func:`ik_planar_2r` and
    q3 = phi − q1 − q2 (wrapped to (−pi, pi]).

    References:
        003 (2.91)-(2.92) (three-link planar arm, wrist point then the 2R solution).
    """
    q12 = ik_planar_2r(x - l3 * math.cos(phi), y - l3 * math.sin(phi), l1, l2, elbow)
    return np.array([q12[0], q12[1], _wrap(phi - q12[0] - q12[1])])


def ik_rp_planar(x: float, y: float) -> Array:
    """Inverse kinematics of the RP planar arm (rp_planar): q1 = Atan2(y, x), q2 = sqrt(x² + y²).

    References:
        003 ch. 2 solutions (cylindrical arm: ϑ1 = Atan2(−px, py), d3 = sqrt(px² + py²); here q1 = 0 is +x).
    """
    return np.array([math.atan2(y, x), math.hypot(x, y)])


def ik_scara(p: Sequence[float] | Array, phi: float, a1: float, a2: float, elbow: int = 1) -> Array:
    """Inverse kinematics of the SCARA of :func:`scara_dh`: q = [theta1, theta2, d3, theta4].

    References:
        003 ch. 2 SCARA solution after (S2.3): theta1, theta2 from the 2R arm, d3 = pz,
        theta4 = phi − theta1 − theta2.
    """
    pv = _as_vec(p, "p", 3)
    q12 = ik_planar_2r(float(pv[0]), float(pv[1]), a1, a2, elbow)
    return np.array([q12[0], q12[1], float(pv[2]), _wrap(phi - q12[0] - q12[1])])


def _wrap(angle: float) -> float:
    """Wrap an angle to (−pi, pi]."""
    w = math.atan2(math.sin(angle), math.cos(angle))
    return math.pi if w == -math.pi else w


def wrap_angle(angle: float | Array) -> Array:
    """Wrap angle(s) to [−pi, pi) elementwise."""
    a = np.asarray(angle, dtype=float)
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi, dtype=float)
