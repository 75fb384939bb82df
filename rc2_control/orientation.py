"""Orientation in 3-D: representations, orientation errors and their Jacobians (pure numpy).

Rotation matrices are 3x3 arrays; unit quaternions are arrays ``(x, y, z, w)`` (the ROS order of
``geometry_msgs/Quaternion``; the book writes Q = {η, ε} with η = w, ε = (x, y, z)).

Orientation errors of an end effector with rotation R_e towards a desired R_d (all in the base
frame), 003 ch. 3, §3.7.3:

* ``axis_angle``: R(ϑ, r) = R_d R_eᵀ, e_O = r sin ϑ = ½ (n_e × n_d + s_e × s_d + a_e × a_d)
  (003 (3.84)-(3.85)); ė_O = Lᵀ ω_d − L ω_e with L = −½ (S(n_d) S(n_e) + S(s_d) S(s_e) + S(a_d) S(a_e))
  (003 (3.86)-(3.87)); CLIK with ω_e = L⁻¹ (Lᵀ ω_d + K_O e_O) gives ė_O = −K_O e_O;
* ``quaternion``: ΔQ = Q_d * Q_e⁻¹, e_O = Δε = η_e ε_d − η_d ε_e − S(ε_d) ε_e (003 (3.91)); CLIK with
  ω_e = ω_d + K_O e_O (003 (3.96)) drives the error angle ϑ by ϑ̇ = −K_O sin(ϑ/2), i.e.
  tan(ϑ/4) = tan(ϑ_0/4) e^{−K_O t / 2} (derived here: the error rotation turns about its own
  axis at |K_O Δε| = K_O sin(ϑ/2));
* ``euler_zyz`` / ``euler_rpy``: e_O = φ_d − φ_e (wrapped to (−π, π]) with the analytical Jacobian
  J_A = T_A(φ)⁻¹ J (:func:`rc2_control.kinematics.analytic_jacobian`), 003 (3.66)-(3.70).

References:
    003 ch. 2 (2.19)-(2.22) (Euler angles), (2.27)-(2.33) (angle and axis, unit quaternion) and
    ch. 3 §3.7.3 (3.83)-(3.97) with solution (S3.11)-(S3.13) (quaternion propagation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
ErrorKind = Literal["axis_angle", "quaternion", "euler_zyz", "euler_rpy"]
ERROR_KINDS: tuple[str, ...] = ("axis_angle", "quaternion", "euler_zyz", "euler_rpy")

#: sin ϑ below which an axis is taken from the symmetric part of R (near ϑ = π) [1].
_NEAR_PI = 1e-6


def skew(w: Sequence[float] | Array) -> Array:
    """S(w) with S(w) v = w × v (3x3); 003 (3.9)."""
    x, y, z = (float(c) for c in np.asarray(w, dtype=float).reshape(3))
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_from_axis_angle(axis: Sequence[float] | Array, angle: float) -> Array:
    """R(ϑ, r) = I + sin ϑ S(r) + (1 − cos ϑ) S(r)² (Rodrigues), 003 (2.25); ``axis`` is normalised."""
    r = np.asarray(axis, dtype=float).reshape(3)
    norm = float(np.linalg.norm(r))
    if norm < 1e-15:
        return np.eye(3)
    K = skew(r / norm)
    return np.asarray(np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K), dtype=float)


def rotation_from_vector(v: Sequence[float] | Array) -> Array:
    """exp(S(v)): the rotation of angle |v| about v/|v| (identity for v = 0)."""
    vv = np.asarray(v, dtype=float).reshape(3)
    return rotation_from_axis_angle(vv, float(np.linalg.norm(vv)))


def axis_angle(R: Array) -> tuple[Array, float]:
    """Unit axis r and angle ϑ ∈ [0, π] with R = R(ϑ, r), 003 (2.27)-(2.28).

    Robust near both ends: for ϑ ≈ 0 the axis is arbitrary (z is returned), for ϑ ≈ π it comes from
    the symmetric part (R + I)/2 = r rᵀ (with the sign fixed by the skew part).
    """
    M = np.asarray(R, dtype=float)
    v = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])  # 2 sin ϑ r
    s = 0.5 * float(np.linalg.norm(v))
    c = 0.5 * (float(np.trace(M)) - 1.0)
    angle = math.atan2(s, c)
    if s < 1e-15 and c > 0:
        return np.array([0.0, 0.0, 1.0]), 0.0
    if s < _NEAR_PI and c < 0:
        B = 0.5 * (M + M.T + 2.0 * np.eye(3)) / (1.0 - c)  # = r rᵀ (exact at ϑ = π)
        j = int(np.argmax(np.diag(B)))
        r = B[j] / math.sqrt(max(B[j, j], 1e-300))
        if float(r @ v) < 0:
            r = -r
        return r / float(np.linalg.norm(r)), angle
    return v / (2.0 * s), angle


def rotation_vector(R: Array) -> Array:
    """ϑ r (3,), the logarithm of R (|result| ≤ π)."""
    r, angle = axis_angle(R)
    return np.asarray(angle * r, dtype=float)


def quaternion_from_matrix(R: Array) -> Array:
    """Unit quaternion (x, y, z, w), w ≥ 0, of a rotation matrix (Shepperd's branch choice).

    003 (2.30)-(2.31) give η = ½ sqrt(1 + tr R) and ε from the skew part with sgn(); taking the
    largest of the four squared components as the pivot keeps it accurate near ϑ = π, where
    (2.31) loses the signs.
    """
    M = np.asarray(R, dtype=float)
    tr = float(np.trace(M))
    d = (tr, float(M[0, 0]), float(M[1, 1]), float(M[2, 2]))
    k = int(np.argmax(d))
    if k == 0:
        w = 0.5 * math.sqrt(max(1.0 + tr, 0.0))
        f = 0.25 / w
        q = np.array([(M[2, 1] - M[1, 2]) * f, (M[0, 2] - M[2, 0]) * f, (M[1, 0] - M[0, 1]) * f, w])
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        qi = 0.5 * math.sqrt(max(1.0 + 2.0 * M[i, i] - tr, 0.0))
        f = 0.25 / qi
        q = np.zeros(4)
        q[i] = qi
        q[j] = (M[j, i] + M[i, j]) * f
        q[m] = (M[m, i] + M[i, m]) * f
        q[3] = (M[m, j] - M[j, m]) * f
    if q[3] < 0:
        q = -q
    return np.asarray(q / float(np.linalg.norm(q)), dtype=float)


def matrix_from_quaternion(quat: Sequence[float] | Array) -> Array:
    """Rotation matrix of a quaternion (x, y, z, w) (normalised first), 003 (2.33)."""
    q = np.asarray(quat, dtype=float).reshape(4)
    norm = float(np.linalg.norm(q))
    if not math.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"quaternion must be finite and nonzero, got {q.tolist()}")
    x, y, z, w = q / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def quaternion_multiply(a: Sequence[float] | Array, b: Sequence[float] | Array) -> Array:
    """Quaternion product a * b, both (x, y, z, w); 003 (3.92): η = η_a η_b − ε_aᵀ ε_b,
    ε = η_a ε_b + η_b ε_a + ε_a × ε_b."""
    qa = np.asarray(a, dtype=float).reshape(4)
    qb = np.asarray(b, dtype=float).reshape(4)
    ea, eb = qa[:3], qb[:3]
    eps = qa[3] * eb + qb[3] * ea + np.cross(ea, eb)
    return np.array([eps[0], eps[1], eps[2], qa[3] * qb[3] - float(ea @ eb)])


def slerp(q0: Sequence[float] | Array, q1: Sequence[float] | Array, s: float) -> Array:
    """Spherical linear interpolation between unit quaternions (x, y, z, w), s ∈ [0, 1].

    Takes the shorter arc (q1 → −q1 when q0·q1 < 0): the rotation of q0 turned about the fixed axis
    of q1 q0⁻¹ by the fraction s of its angle; the same path as the angle-axis interpolation
    R0 R(s ϑ, r) of 003 ch. 4 (orientation in the operational space).
    """
    a = np.asarray(q0, dtype=float).reshape(4)
    b = np.asarray(q1, dtype=float).reshape(4)
    a = a / float(np.linalg.norm(a))
    b = b / float(np.linalg.norm(b))
    dot = float(a @ b)
    if dot < 0.0:
        b, dot = -b, -dot
    dot = min(1.0, dot)
    omega = math.acos(dot)
    if omega < 1e-9:
        out = a + s * (b - a)
    else:
        out = (math.sin((1.0 - s) * omega) * a + math.sin(s * omega) * b) / math.sin(omega)
    return np.asarray(out / float(np.linalg.norm(out)), dtype=float)


# --- Euler angles (003 (2.19)-(2.22)), right at the representation singularities ---------------------

#: sin θ (ZYZ) or cos θ (RPY) below which only a sum or difference of the outer angles is defined;
#: the first angle is then set to 0 and the last one carries the whole rotation about z (or x).
EULER_SINGULAR = 1e-9


def euler_zyz(R: Array) -> Array:
    """ZYZ Euler angles (φ, ϑ, ψ) with R = Rz(φ) Ry(ϑ) Rz(ψ), ϑ ∈ [0, π]; 003 (2.19)-(2.20).

    At ϑ = 0 (R = Rz(φ + ψ)) and ϑ = π (R = Rz(φ) Ry(π) Rz(ψ), only φ − ψ defined), φ = 0 and
    ψ = Atan2(r21, r11) resp. Atan2(r21, r22), so that the angles always rebuild R.
    """
    M = np.asarray(R, dtype=float)
    s_theta = math.hypot(M[0, 2], M[1, 2])
    theta = math.atan2(s_theta, M[2, 2])
    if s_theta > EULER_SINGULAR:
        return np.array([math.atan2(M[1, 2], M[0, 2]), theta, math.atan2(M[2, 1], -M[2, 0])])
    if M[2, 2] > 0:  # Rz(ψ): r11 = cψ, r21 = sψ
        return np.array([0.0, theta, math.atan2(M[1, 0], M[0, 0])])
    # Ry(π) Rz(ψ) = [[−cψ, sψ, 0], [sψ, cψ, 0], [0, 0, −1]]
    return np.array([0.0, theta, math.atan2(M[1, 0], M[1, 1])])


def euler_rpy(R: Array) -> Array:
    """Roll-pitch-yaw (φ, ϑ, ψ) with R = Rz(φ) Ry(ϑ) Rx(ψ), ϑ ∈ [−π/2, π/2]; 003 (2.21)-(2.22).

    At ϑ = ±π/2 only ψ − φ (ϑ = π/2) or ψ + φ (ϑ = −π/2) is defined; φ = 0 and
    ψ = Atan2(±r12, r22) then (Ry(π/2) Rx(ψ) has r12 = sψ, r22 = cψ; Ry(−π/2) Rx(ψ) has r12 = −sψ).
    """
    M = np.asarray(R, dtype=float)
    c_theta = math.hypot(M[2, 1], M[2, 2])
    theta = math.atan2(-M[2, 0], c_theta)
    if c_theta > EULER_SINGULAR:
        return np.array([math.atan2(M[1, 0], M[0, 0]), theta, math.atan2(M[2, 1], M[2, 2])])
    sign = 1.0 if M[2, 0] < 0 else -1.0  # r31 = −sin ϑ
    return np.array([0.0, theta, math.atan2(sign * M[0, 1], M[1, 1])])


def rot_x3(a: float) -> Array:
    """Elementary rotation about x (3x3), 003 (2.6)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y3(a: float) -> Array:
    """Elementary rotation about y (3x3), 003 (2.6)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z3(a: float) -> Array:
    """Elementary rotation about z (3x3), 003 (2.6)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def matrix_from_euler(angles: Sequence[float] | Array, convention: Literal["zyz", "rpy"] = "zyz") -> Array:
    """R of ZYZ (Rz Ry Rz, 003 (2.18)) or RPY (Rz Ry Rx, 003 (2.21)) angles (φ, ϑ, ψ)."""
    phi, theta, psi = (float(a) for a in np.asarray(angles, dtype=float).reshape(3))
    if convention == "zyz":
        return rot_z3(phi) @ rot_y3(theta) @ rot_z3(psi)
    if convention == "rpy":
        return rot_z3(phi) @ rot_y3(theta) @ rot_x3(psi)
    raise ValueError(f"convention must be 'zyz' or 'rpy', got {convention!r}")


# --- orientation errors (003 §3.7.3) ---------------------------------------------------------------------


def _wrap(a: Array) -> Array:
    return np.asarray(np.arctan2(np.sin(a), np.cos(a)), dtype=float)


def orientation_error(R_d: Array, R_e: Array, kind: ErrorKind = "axis_angle") -> Array:
    """Orientation error e_O (3,) of R_e towards R_d (see the module docstring).

    Args:
        R_d: desired rotation (3x3, base frame).
        R_e: actual rotation (3x3, base frame).
        kind: ``axis_angle`` (r sin ϑ, 003 (3.85)), ``quaternion`` (Δε, 003 (3.91)), ``euler_zyz`` or
            ``euler_rpy`` (φ_d − φ_e, wrapped).
    """
    Rd = np.asarray(R_d, dtype=float)
    Re = np.asarray(R_e, dtype=float)
    if kind == "axis_angle":
        return np.asarray(0.5 * (np.cross(Re[:, 0], Rd[:, 0]) + np.cross(Re[:, 1], Rd[:, 1])
                                 + np.cross(Re[:, 2], Rd[:, 2])), dtype=float)
    if kind == "quaternion":
        # ΔQ = Q_d * Q_e⁻¹ is the quaternion of R_d R_eᵀ; its vector part is η_e ε_d − η_d ε_e − S(ε_d) ε_e
        # (003 (3.91)), taken with Δη ≥ 0 (the shorter way round)
        return np.asarray(quaternion_from_matrix(Rd @ Re.T)[:3], dtype=float)
    if kind == "euler_zyz":
        return _wrap(euler_zyz(Rd) - euler_zyz(Re))
    if kind == "euler_rpy":
        return _wrap(euler_rpy(Rd) - euler_rpy(Re))
    raise ValueError(f"orientation error kind must be one of {list(ERROR_KINDS)}, got {kind!r}")


def axis_angle_L(R_d: Array, R_e: Array) -> Array:
    """L = −½ (S(n_d) S(n_e) + S(s_d) S(s_e) + S(a_d) S(a_e)) (3x3), 003 (3.87): ė_O = Lᵀ ω_d − L ω_e.

    L is invertible while the error angle ϑ is below π/2 (det L = 0 at ϑ = π/2); CLIK divides by it.
    """
    Rd = np.asarray(R_d, dtype=float)
    Re = np.asarray(R_e, dtype=float)
    L = np.zeros((3, 3))
    for k in range(3):
        L -= skew(Rd[:, k]) @ skew(Re[:, k])
    return 0.5 * L


def pose_error(T_d: Array, T_e: Array, kind: ErrorKind = "axis_angle") -> Array:
    """6-D pose error [p_d − p_e; e_O] (6,) of two homogeneous transforms (4x4)."""
    Td = np.asarray(T_d, dtype=float)
    Te = np.asarray(T_e, dtype=float)
    return np.concatenate([Td[:3, 3] - Te[:3, 3], orientation_error(Td[:3, :3], Te[:3, :3], kind)])


def transform(R: Array, p: Sequence[float] | Array) -> Array:
    """Homogeneous transform (4x4) from a rotation (3x3) and a position (3,)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(p, dtype=float).reshape(3)
    return T
