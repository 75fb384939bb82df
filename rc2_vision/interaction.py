"""Interaction matrices (image Jacobians of features w.r.t. the camera twist) and the image Jacobian.

Convention: the camera moves with the twist (v, omega) expressed in its own optical frame, the
observed points are fixed in the world, and a feature vector s moves as s_dot = L(s, Z) [v; omega].
A point P = (X, Y, Z) in the camera frame moves as P_dot = -v - omega x P (002 eq. (165)); its
normalised projection (x, y) = (X/Z, Y/Z) then obeys (002 eq. (166) with lambda = 1)

    L_p = [[-1/Z,    0, x/Z,   x y, -(1 + x^2),  y],
           [   0, -1/Z, y/Z, 1 + y^2,     -x y, -x]].

Pixel coordinates scale the rows by f_x, f_y. Other features follow by the chain rule from the
point matrices: the distance between two points (002 eq. (167)), a segment (midpoint, length,
angle: the features of 003 Problem 10.5), discrete image moments m_ij = sum_k x_k^i y_k^j of a set
of points (the point-set version of 002 eq. (168)), and an image line (rho, theta) of a 3-D line
lying in a plane A X + B Y + C Z + D = 0 not through the optical centre.

The image Jacobian (002 eqs. (169)-(170)) is J(s, Z, q) = L(s, Z) J_c(q), with J_c the geometric
Jacobian of the camera frame expressed in camera axes.

References:
    002 §19.1.3-19.2, eqs. (163)-(170); 003 Problems 10.4-10.5 (segment features).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _points(xy: ArrayLike, Z: ArrayLike) -> tuple[FloatArray, FloatArray]:
    p = np.atleast_2d(np.asarray(xy, dtype=float))
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {np.shape(xy)}")
    z = np.broadcast_to(np.asarray(Z, dtype=float), (p.shape[0],)).astype(float)
    if np.any(~(z > 0)) or not np.all(np.isfinite(p)):
        raise ValueError("point depths must be > 0 and coordinates finite")
    return p, z


def point_matrix(x: float, y: float, Z: float) -> FloatArray:
    """2x6 interaction matrix of one normalised image point (002 eq. (166), lambda = 1).

    Args:
        x, y: normalised coordinates X/Z, Y/Z.
        Z: depth of the point in the camera frame [m] (> 0).
    """
    if not Z > 0:
        raise ValueError(f"depth Z = {Z} must be > 0")
    return np.array([
        [-1.0 / Z, 0.0, x / Z, x * y, -(1.0 + x * x), y],
        [0.0, -1.0 / Z, y / Z, 1.0 + y * y, -x * y, -x],
    ])


def points_matrix(xy: ArrayLike, Z: ArrayLike) -> FloatArray:
    """(2N)x6 stacked interaction matrix of N normalised points (rows x1, y1, x2, y2, ...)."""
    p, z = _points(xy, Z)
    return np.vstack([point_matrix(float(a), float(b), float(c)) for (a, b), c in zip(p, z)])


def pixel_points_matrix(uv: ArrayLike, Z: ArrayLike, fx: float, fy: float, cx: float, cy: float) -> FloatArray:
    """(2N)x6 interaction matrix of N points in pixels: rows of :func:`points_matrix` scaled by fx, fy."""
    p = np.atleast_2d(np.asarray(uv, dtype=float))
    xy = (p - np.array([cx, cy])) / np.array([fx, fy])
    L = points_matrix(xy, Z)
    scale = np.tile([fx, fy], p.shape[0])
    out: FloatArray = L * scale[:, None]
    return out


def stack(*matrices: ArrayLike) -> FloatArray:
    """Stack the interaction matrices of several features (s = [s_1; s_2; ...])."""
    if not matrices:
        raise ValueError("nothing to stack")
    out: FloatArray = np.vstack([np.atleast_2d(np.asarray(m, dtype=float)) for m in matrices])
    if out.shape[1] != 6:
        raise ValueError(f"interaction matrices have 6 columns, got {out.shape[1]}")
    return out


# --- features derived from points -------------------------------------------------------------------

def distance(xy1: ArrayLike, xy2: ArrayLike) -> float:
    """Image distance d between two points."""
    d = np.asarray(xy2, dtype=float) - np.asarray(xy1, dtype=float)
    return float(math.hypot(d[0], d[1]))


def distance_matrix(xy1: ArrayLike, xy2: ArrayLike, Z1: float, Z2: float) -> FloatArray:
    """1x6 interaction matrix of the distance between two points (002 eq. (167)).

    d_dot = (1/d) [x1 - x2, y1 - y2, x2 - x1, y2 - y1] [L_p1; L_p2] [v; omega].
    """
    p1, p2 = np.asarray(xy1, dtype=float), np.asarray(xy2, dtype=float)
    d = distance(p1, p2)
    if not d > 0:
        raise ValueError("the two points coincide: their distance has no derivative")
    row = np.concatenate([p1 - p2, p2 - p1]) / d
    out: FloatArray = (row @ points_matrix(np.vstack([p1, p2]), [Z1, Z2]))[None, :]
    return out


def segment_features(xy1: ArrayLike, xy2: ArrayLike) -> FloatArray:
    """Segment features [x_m, y_m, L, alpha]: midpoint, length, angle atan2(y2 - y1, x2 - x1).

    References:
        003 Problem 10.5 (pose estimation from a line segment P1 P2).
    """
    p1, p2 = np.asarray(xy1, dtype=float), np.asarray(xy2, dtype=float)
    d = p2 - p1
    return np.array([0.5 * (p1[0] + p2[0]), 0.5 * (p1[1] + p2[1]), math.hypot(d[0], d[1]), math.atan2(d[1], d[0])])


def segment_features_jacobian(xy1: ArrayLike, xy2: ArrayLike) -> FloatArray:
    """4x4 derivative of :func:`segment_features` w.r.t. (x1, y1, x2, y2)."""
    p1, p2 = np.asarray(xy1, dtype=float), np.asarray(xy2, dtype=float)
    dx, dy = p2 - p1
    L2 = dx * dx + dy * dy
    if not L2 > 0:
        raise ValueError("degenerate segment (zero length)")
    L = math.sqrt(L2)
    return np.array([
        [0.5, 0.0, 0.5, 0.0],
        [0.0, 0.5, 0.0, 0.5],
        [-dx / L, -dy / L, dx / L, dy / L],
        [dy / L2, -dx / L2, -dy / L2, dx / L2],
    ])


def segment_matrix(xy1: ArrayLike, xy2: ArrayLike, Z1: float, Z2: float) -> FloatArray:
    """4x6 interaction matrix of the segment features [x_m, y_m, L, alpha] of P1 P2."""
    out: FloatArray = segment_features_jacobian(xy1, xy2) @ points_matrix(np.vstack([xy1, xy2]), [Z1, Z2])
    return out


def point_moments(xy: ArrayLike, i: int, j: int) -> float:
    """Discrete moment m_ij = sum_k x_k^i y_k^j of a set of image points (002 eq. (168), point set)."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))
    return float(np.sum(p[:, 0] ** i * p[:, 1] ** j))


def moment_matrix(xy: ArrayLike, Z: ArrayLike, i: int, j: int) -> FloatArray:
    """1x6 interaction matrix of the discrete moment m_ij of a set of points.

    dm_ij/d(x_k, y_k) = (i x_k^(i-1) y_k^j, j x_k^i y_k^(j-1)), chained with each point's L_p.
    """
    if i < 0 or j < 0:
        raise ValueError(f"moment orders must be >= 0, got ({i}, {j})")
    p, z = _points(xy, Z)
    x, y = p[:, 0], p[:, 1]
    dx = i * x ** max(i - 1, 0) * y ** j if i > 0 else np.zeros_like(x)
    dy = j * x ** i * y ** max(j - 1, 0) if j > 0 else np.zeros_like(y)
    grad = np.column_stack([dx, dy]).reshape(-1)
    out: FloatArray = (grad @ points_matrix(p, z))[None, :]
    return out


def centroid_area_matrix(xy: ArrayLike, Z: ArrayLike) -> FloatArray:
    """3x6 interaction matrix of the centroid (x_g, y_g) = (m10, m01) / m00 and of m20 + m02 - (m10^2 + m01^2)/m00.

    The third feature (the points' spread about their centroid, an area-like measure that grows as
    1/Z^2 on approach) controls the depth; with the centroid this is the decoupled choice of
    moment features for a planar set of points.
    """
    p, z = _points(xy, Z)
    n = float(p.shape[0])
    Lm = {ij: moment_matrix(p, z, *ij)[0] for ij in ((1, 0), (0, 1), (2, 0), (0, 2))}
    m10, m01 = point_moments(p, 1, 0), point_moments(p, 0, 1)
    spread = Lm[(2, 0)] + Lm[(0, 2)] - (2.0 * m10 * Lm[(1, 0)] + 2.0 * m01 * Lm[(0, 1)]) / n
    return np.vstack([Lm[(1, 0)] / n, Lm[(0, 1)] / n, spread])


def centroid_area_features(xy: ArrayLike) -> FloatArray:
    """The features of :func:`centroid_area_matrix`: [x_g, y_g, m20 + m02 - (m10^2 + m01^2)/m00]."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))
    n = float(p.shape[0])
    m10, m01 = point_moments(p, 1, 0), point_moments(p, 0, 1)
    return np.array([m10 / n, m01 / n, point_moments(p, 2, 0) + point_moments(p, 0, 2) - (m10 ** 2 + m01 ** 2) / n])


def line_features(xy1: ArrayLike, xy2: ArrayLike) -> FloatArray:
    """(rho, theta) of the image line through two points: x cos(theta) + y sin(theta) = rho.

    theta is the direction of the line's normal, chosen in (-pi/2, pi/2] (rho may be negative).
    """
    p1, p2 = np.asarray(xy1, dtype=float), np.asarray(xy2, dtype=float)
    d = p2 - p1
    theta = math.atan2(d[0], -d[1])  # normal (-dy, dx) rotated: n = (cos, sin) perpendicular to d
    if theta > math.pi / 2:
        theta -= math.pi
    elif theta <= -math.pi / 2:
        theta += math.pi
    rho = p1[0] * math.cos(theta) + p1[1] * math.sin(theta)
    return np.array([rho, theta])


def line_matrix(rho: float, theta: float, plane: Sequence[float]) -> FloatArray:
    """2x6 interaction matrix of an image line (rho, theta) (rows rho, theta).

    Args:
        rho, theta: the line x cos(theta) + y sin(theta) = rho (normalised coordinates).
        plane: (A, B, C, D) of a plane A X + B Y + C Z + D = 0 (camera frame) that contains the
            3-D line and does not pass through the optical centre (D != 0).

    With lambda_rho = (A rho cos(theta) + B rho sin(theta) + C) / D and
    lambda_theta = (A sin(theta) - B cos(theta)) / D (the classical line matrix of Espiau, Chaumette
    and Rives, checked against the numerical derivative in tests/unit/test_vision_interaction.py).
    """
    A, B, C, D = (float(v) for v in plane)
    if D == 0.0:
        raise ValueError("the plane through the line must not contain the optical centre (D != 0)")
    c, s = math.cos(theta), math.sin(theta)
    lr = (A * rho * c + B * rho * s + C) / D
    lt = (A * s - B * c) / D
    return np.array([
        [lr * c, lr * s, -lr * rho, (1.0 + rho * rho) * s, -(1.0 + rho * rho) * c, 0.0],
        [lt * c, lt * s, -lt * rho, -rho * c, -rho * s, -1.0],
    ])


# --- camera and image Jacobians -----------------------------------------------------------------------

def skew(w: ArrayLike) -> FloatArray:
    """3x3 cross-product matrix [w]x."""
    a, b, c = (float(v) for v in np.asarray(w, dtype=float))
    return np.array([[0.0, -c, b], [c, 0.0, -a], [-b, a, 0.0]])


def twist_transform(T_a_b: ArrayLike) -> FloatArray:
    """6x6 adjoint of T_a_b: maps a twist [v; omega] expressed in frame b to frame a.

    [v_a; omega_a] = [[R, [p]x R], [0, R]] [v_b; omega_b], with T_a_b = (R, p).
    """
    T = np.asarray(T_a_b, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    X = np.zeros((6, 6))
    X[:3, :3] = R
    X[:3, 3:] = skew(p) @ R
    X[3:, 3:] = R
    return X


def camera_jacobian(J_frame_world: ArrayLike, T_world_frame: ArrayLike, T_frame_cam: ArrayLike) -> FloatArray:
    """6xn geometric Jacobian of a camera rigidly mounted on a robot frame, in camera axes.

    Args:
        J_frame_world: 6xn Jacobian of the mounting frame, [v; omega] of its origin in world axes
            (``RobotModel.jacobian``: LOCAL_WORLD_ALIGNED).
        T_world_frame: 4x4 pose of the mounting frame (``RobotModel.fk``).
        T_frame_cam: 4x4 pose of the optical frame in the mounting frame.

    Returns:
        J_c with [v_c; omega_c] = J_c qd, the camera origin's velocity and the angular velocity,
        both expressed in the optical frame.
    """
    J = np.asarray(J_frame_world, dtype=float)
    Twf, Tfc = np.asarray(T_world_frame, dtype=float), np.asarray(T_frame_cam, dtype=float)
    R_wc = Twf[:3, :3] @ Tfc[:3, :3]
    r = Twf[:3, :3] @ Tfc[:3, 3]  # frame origin -> camera origin, world axes
    v = J[:3] - skew(r) @ J[3:]  # v_c = v_f + omega x r
    out: FloatArray = np.vstack([R_wc.T @ v, R_wc.T @ J[3:]])
    return out


def image_jacobian(L: ArrayLike, J_camera: ArrayLike) -> FloatArray:
    """Image Jacobian J(s, Z, q) = L(s, Z) J_c(q) (002 eq. (170)): s_dot = J qd."""
    out: FloatArray = np.asarray(L, dtype=float) @ np.asarray(J_camera, dtype=float)
    return out


def fixed_camera_jacobian(J_frame_world: ArrayLike, T_world_frame: ArrayLike, T_world_cam: ArrayLike) -> FloatArray:
    """6xn Jacobian of the equivalent camera twist for a fixed camera watching a target on a robot frame.

    Eye-to-hand: the camera stays at ``T_world_cam`` and the target moves with the frame. A target
    point P (camera axes) then moves as P_dot = R_cw (v_f + omega x (p - o_f)); writing p - o_f =
    (p - o_c) + (o_c - o_f) gives P_dot = -v_eq - omega_eq x P with

        v_eq = -R_cw (v_f + omega x (o_c - o_f)),   omega_eq = -R_cw omega,

    i.e. the twist of a camera rigidly attached to the frame at its current relative pose, with the sign
    flipped. So the point interaction matrix of 002 eq. (166) applies unchanged: s_dot = L J_eq qd.

    Args:
        J_frame_world: 6xn Jacobian of the frame carrying the target (``RobotModel.jacobian``).
        T_world_frame: 4x4 pose of that frame (``RobotModel.fk``).
        T_world_cam: 4x4 pose of the fixed camera's optical frame in the world.

    Returns:
        J_eq (6xn): [v_eq; omega_eq] = J_eq qd, in the optical frame.
    """
    Twf = np.asarray(T_world_frame, dtype=float)
    T_frame_cam = np.linalg.inv(Twf) @ np.asarray(T_world_cam, dtype=float)
    out: FloatArray = -camera_jacobian(J_frame_world, Twf, T_frame_cam)
    return out
