"""Interaction with the environment: constrained dynamics, selection matrices, impedance equilibrium.

Pure functions (numpy) used by the interaction laws (:mod:`rc2_control.laws.interaction`) and by
their tests:

- constrained robot dynamics M q̈ + n = u + Aᵀ λ under h(q) = 0 with A = ∂h/∂q: the multipliers
  λ = (A M⁻¹ Aᵀ)⁻¹ (A M⁻¹ (n − u) − Ȧ q̇) (002 eq. (128)) and the accelerations of eq. (129), with
  the inertia-weighted pseudo-inverse A#_M = M⁻¹ Aᵀ (A M⁻¹ Aᵀ)⁻¹;
- the natural/artificial constraint formalism of 003 chapter 9: a task frame R_c, the force
  selection S_f (columns spanning the admissible contact forces) and the velocity selection S_v
  (columns spanning the admissible motions), their weighted pseudo-inverses
  S# = (Sᵀ W S)⁻¹ Sᵀ W and the least-squares force parameters λ = (S_fᵀ W S_f)⁻¹ S_fᵀ W h_e
  (003 ch. 9: minimise ½ (h_e − S_f λ)ᵀ W (h_e − S_f λ)), which do not depend on W when h_e lies
  in R(S_f);
- the equilibrium of impedance control against an elastic environment,
  r_E = (K_m + K_e)⁻¹ (K_m r_d + K_e r_e) (002 eqs. (147)-(149), §17.3.5).

References:
    002 §16.4 eqs. (125)-(129), §17.3 eqs. (147)-(149), §18.1-18.2; 003 chapter 9 (selection
    matrices, weighted pseudo-inverses, Problems 9.9-9.10).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec = NDArray[np.float64]
Mat = NDArray[np.float64]


def _mat(x: ArrayLike, what: str) -> Mat:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2 or not np.isfinite(a).all():
        raise ValueError(f"{what}: expected a finite matrix, got shape {a.shape}")
    return a


def weighted_pinv(S: ArrayLike, W: ArrayLike | None = None) -> Mat:
    """Weighted left pseudo-inverse S# = (Sᵀ W S)⁻¹ Sᵀ W of a full-column-rank S (003 ch. 9).

    Args:
        S: (m, k) selection matrix, k <= m, full column rank.
        W: (m, m) symmetric positive definite weight (None = identity).

    Returns:
        (k, m) S#, with S# S = I.

    Raises:
        ValueError: S is not of full column rank or W has the wrong size.
    """
    Sa = _mat(S, "S")
    Wa = np.eye(Sa.shape[0]) if W is None else _mat(W, "W")
    if Wa.shape != (Sa.shape[0], Sa.shape[0]):
        raise ValueError(f"W: expected shape {(Sa.shape[0], Sa.shape[0])}, got {Wa.shape}")
    G = Sa.T @ Wa @ Sa
    if np.linalg.matrix_rank(G) < Sa.shape[1]:
        raise ValueError("S must have full column rank (Sᵀ W S singular)")
    out: Mat = np.asarray(np.linalg.solve(G, Sa.T @ Wa), dtype=float)
    return out


def force_parameters(S_f: ArrayLike, h_e: ArrayLike, W: ArrayLike | None = None) -> Vec:
    """λ = (S_fᵀ W S_f)⁻¹ S_fᵀ W h_e: the force parameters closest to h_e in the W norm (003 ch. 9).

    Args:
        S_f: (m, k) force selection matrix.
        h_e: (m,) measured wrench (any sign convention; λ follows it).
        W: (m, m) weight (None = identity). 003 uses W = C, the environment compliance, or K.

    Returns:
        (k,) λ.
    """
    out: Vec = weighted_pinv(S_f, W) @ np.asarray(h_e, dtype=float)
    return out


def velocity_parameters(S_v: ArrayLike, v_e: ArrayLike, W: ArrayLike | None = None) -> Vec:
    """ν = (S_vᵀ W S_v)⁻¹ S_vᵀ W v_e: the motion parameters of a measured velocity (003 ch. 9)."""
    out: Vec = weighted_pinv(S_v, W) @ np.asarray(v_e, dtype=float)
    return out


def projector(S: ArrayLike, W: ArrayLike | None = None) -> Mat:
    """P = S S#: the (W-oblique) projector onto R(S), e.g. P_f = S_f S_f# (003 ch. 9)."""
    Sa = _mat(S, "S")
    return Sa @ weighted_pinv(Sa, W)


def selection_matrices(R_c: ArrayLike, force_axes: str, rows: list[int] | None = None) -> tuple[Mat, Mat]:
    """S_f and S_v of a task frame, in the base frame's task rows.

    The task frame's axes (columns of R_c, named x, y, z) named in ``force_axes`` are force
    controlled (artificial force constraints); the others that have a component in the task space
    are motion controlled (artificial velocity constraints, 002 §18.1).

    Args:
        R_c: (3, 3) rotation world <- task frame.
        force_axes: task-frame axes along which force is controlled, e.g. ``"z"``.
        rows: rows of the world frame that are in the task (planar arms: [0, 2]); None = all.

    Returns:
        (S_f (m, k), S_v (m, m - k)), with [S_f S_v] orthonormal.

    Raises:
        ValueError: bad axis names, or the axes do not span the task space.
    """
    R = _mat(R_c, "R_c")
    if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
        raise ValueError("R_c must be a 3x3 rotation matrix")
    if any(a not in "xyz" for a in force_axes) or len(set(force_axes)) != len(force_axes):
        raise ValueError(f"force_axes must be distinct letters among x, y, z; got {force_axes!r}")
    rows = list(range(3)) if rows is None else list(rows)
    Rt = R[rows, :]
    f_idx = ["xyz".index(a) for a in force_axes]
    v_idx = [i for i in range(3) if i not in f_idx and np.linalg.norm(Rt[:, i]) > 1e-9]
    for i in f_idx:
        if abs(np.linalg.norm(Rt[:, i]) - 1.0) > 1e-9:
            raise ValueError(f"task-frame axis {'xyz'[i]} is not in the task space (rows {rows})")
    S = Rt[:, f_idx + v_idx]
    if S.shape[1] != len(rows) or not np.allclose(S.T @ S, np.eye(len(rows)), atol=1e-9):
        raise ValueError("the task frame's axes must span the task space (rotate it within the task plane)")
    return Rt[:, f_idx].copy(), Rt[:, v_idx].copy()


def dynamically_consistent_pinv(A: ArrayLike, M: ArrayLike) -> Mat:
    """A#_M = M⁻¹ Aᵀ (A M⁻¹ Aᵀ)⁻¹, the inertia-weighted pseudo-inverse of 002 eq. (129)."""
    Aa = _mat(A, "A")
    Minv_At = np.linalg.solve(_mat(M, "M"), Aa.T)
    out: Mat = Minv_At @ np.linalg.inv(Aa @ Minv_At)
    return out


def constrained_dynamics(M: ArrayLike, n: ArrayLike, u: ArrayLike, A: ArrayLike,
                         Adot_qd: ArrayLike) -> tuple[Vec, Vec]:
    """Accelerations and multipliers of M q̈ + n = u + Aᵀ λ under A q̈ + Ȧ q̇ = 0 (002 eqs. (127)-(129)).

    Args:
        M: (n, n) inertia. n: (n,) C q̇ + g. u: (n,) joint torques.
        A: (m, n) constraint Jacobian ∂h/∂q. Adot_qd: (m,) Ȧ q̇.

    Returns:
        (q̈ (n,), λ (m,)) with λ = (A M⁻¹ Aᵀ)⁻¹ (A M⁻¹ (n − u) − Ȧ q̇) (002 eq. (128)) and
        M q̈ = [I − Aᵀ (A#_M)ᵀ] (u − n) − M A#_M Ȧ q̇ (002 eq. (129)).
    """
    Ma, Aa = _mat(M, "M"), _mat(A, "A")
    na, ua, ad = (np.asarray(v, dtype=float) for v in (n, u, Adot_qd))
    Minv_At = np.linalg.solve(Ma, Aa.T)
    lam = np.linalg.solve(Aa @ Minv_At, Aa @ np.linalg.solve(Ma, na - ua) - ad)
    qdd = np.linalg.solve(Ma, ua - na + Aa.T @ lam)
    return qdd, lam


def impedance_equilibrium(K_m: ArrayLike, K_e: ArrayLike, r_d: ArrayLike, r_e: ArrayLike) -> Vec:
    """Rest position r_E = (K_m + K_e)⁻¹ (K_m r_d + K_e r_e) of impedance control on an elastic environment.

    At rest (ṙ = r̈ = 0) the impedance model K_m (r_d − r) + F_r = 0 with F_r = K_e (r_e − r)
    (002 eqs. (147)-(149), §17.3.5). K_e may be singular (stiff only along a surface normal).

    Args:
        K_m: (m, m) desired stiffness [N/m]. K_e: (m, m) environment stiffness [N/m].
        r_d: (m,) desired position. r_e: (m,) rest position of the environment (a point of the
            undeformed surface).

    Returns:
        (m,) r_E [m].
    """
    Km, Ke = _mat(K_m, "K_m"), _mat(K_e, "K_e")
    out: Vec = np.linalg.solve(Km + Ke, Km @ np.asarray(r_d, dtype=float) + Ke @ np.asarray(r_e, dtype=float))
    return out


def rpy_matrix(rpy: ArrayLike) -> Mat:
    """Rotation of URDF roll-pitch-yaw angles [rad], R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in np.asarray(rpy, dtype=float).reshape(3))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def expm(A: ArrayLike) -> Mat:
    """Matrix exponential by scaling and squaring of a 20-term Taylor series (small dense matrices).

    Accurate to round-off for the few-by-few matrices of a discretised impedance/admittance model.
    """
    Aa = _mat(A, "A")
    norm = float(np.abs(Aa).sum(axis=1).max()) if Aa.size else 0.0
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0.5 else 0
    X = Aa / (2.0 ** s)
    E = np.eye(Aa.shape[0])
    term = np.eye(Aa.shape[0])
    for k in range(1, 21):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def rotation_log(R: ArrayLike) -> Vec:
    """Rotation vector θ u of a rotation matrix (R = exp([θ u]x)), θ in [0, π].

    Used as the orientation error e_o = log(R_d Rᵀ) (world axes) of a pose impedance.
    """
    Ra = _mat(R, "R")
    c = float(np.clip(0.5 * (np.trace(Ra) - 1.0), -1.0, 1.0))
    theta = float(np.arccos(c))
    w = np.array([Ra[2, 1] - Ra[1, 2], Ra[0, 2] - Ra[2, 0], Ra[1, 0] - Ra[0, 1]])
    if theta < 1e-6:
        out: Vec = 0.5 * w  # sin θ ≈ θ
        return out
    if np.pi - theta < 1e-4:  # near π: the axis from the symmetric part
        B = 0.5 * (Ra + np.eye(3))
        i = int(np.argmax(np.diag(B)))
        u = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
        if u @ w < 0:
            u = -u
        near_pi: Vec = theta * u / np.linalg.norm(u)
        return near_pi
    out = theta / (2.0 * np.sin(theta)) * w
    return out


def plane_stiffness(normal: ArrayLike, k: float) -> Mat:
    """Stiffness matrix k n nᵀ of a frictionless plane with unit normal n (stiff only along n)."""
    nv = np.asarray(normal, dtype=float)
    nv = nv / np.linalg.norm(nv)
    return float(k) * np.outer(nv, nv)
