"""Pose estimation of an object from image features.

* :func:`pose_from_coplanar_points`: analytic, from n >= 4 coplanar points with known object
  coordinates. The planar homography H (normalised image ~ H [X_o, Y_o, 1]) is the null vector of
  the direct linear transform's matrix A, found from its singular value decomposition
  A = U Sigma V^T (003 eq. (S10.1)); H = s [r1, r2, t]. The rotation is the matrix of SO(3)
  closest to Q = [r1, r2, r1 x r2] in the Frobenius norm: with Q = U Sigma V^T,
  tr(R^T Q) <= sum sigma_i, with equality for R = U diag(1, 1, det(U V^T)) V^T (the Procrustes
  argument of 003 S10.1).
* :class:`IterativePoseEstimator`: 003 Problems 10.4-10.5, the estimate x_hat of the 4-DOF pose
  [x, y, z, alpha] of the object frame in the camera frame driven by
  x_hat_dot = K_s J_as^-1(x_hat) (s - s(x_hat)), J_as = ds/dx the analytic Jacobian, integrated
  by Euler with step T_s. With point features (two points) or the segment P1 P2
  ([x_m, y_m, L, alpha]).

References:
    003 §S10.1 (SVD, Procrustes), Problems 10.4, 10.5 (K_s = 160 I_4, T_s = 1 ms, ~30 iterations).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rc2_vision.camera_model import pose4, project_normalized, rot_z, transform_points
from rc2_vision.control import integrate_pose
from rc2_vision.interaction import points_matrix, segment_features, segment_features_jacobian

FloatArray = NDArray[np.float64]


def closest_rotation(Q: ArrayLike) -> FloatArray:
    """The rotation matrix closest to Q (3x3) in the Frobenius norm (SVD, 003 S10.1)."""
    U, _s, Vt = np.linalg.svd(np.asarray(Q, dtype=float))
    D = np.diag([1.0, 1.0, float(np.sign(np.linalg.det(U @ Vt)))])
    R: FloatArray = U @ D @ Vt
    return R


def homography_dlt(src: ArrayLike, dst: ArrayLike) -> FloatArray:
    """3x3 homography H with dst ~ H [src; 1] from n >= 4 point pairs (DLT, null vector by SVD).

    Both point sets are normalised (centroid at 0, mean distance sqrt(2)) before the SVD.
    """
    a, b = np.asarray(src, dtype=float), np.asarray(dst, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 4:
        raise ValueError(f"need n >= 4 point pairs of shape (n, 2), got {a.shape} and {b.shape}")

    def norm(p: FloatArray) -> FloatArray:
        c = p.mean(axis=0)
        s = np.sqrt(2.0) / max(float(np.mean(np.linalg.norm(p - c, axis=1))), 1e-300)
        return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])

    Ta, Tb = norm(a), norm(b)
    ah = np.column_stack([a, np.ones(len(a))]) @ Ta.T
    bh = np.column_stack([b, np.ones(len(b))]) @ Tb.T
    rows = []
    for (x, y, w), (u, v, r) in zip(ah, bh):
        rows.append([0.0, 0.0, 0.0, -r * x, -r * y, -r * w, v * x, v * y, v * w])
        rows.append([r * x, r * y, r * w, 0.0, 0.0, 0.0, -u * x, -u * y, -u * w])
    _U, _S, Vt = np.linalg.svd(np.array(rows))
    Hn = Vt[-1].reshape(3, 3)
    H: FloatArray = np.linalg.inv(Tb) @ Hn @ Ta
    return H / H[2, 2] if abs(H[2, 2]) > 1e-12 else H


def pose_from_coplanar_points(object_xy: ArrayLike, image_xy: ArrayLike) -> FloatArray:
    """Pose T_cam_obj (4x4) from n >= 4 coplanar object points and their normalised image points.

    Args:
        object_xy: (n, 2) coordinates [m] of the points in the object frame, all with Z_o = 0.
        image_xy: (n, 2) normalised image coordinates (x, y) = ((u - cx)/fx, (v - cy)/fy).

    Returns:
        T_cam_obj: rotation from the Procrustes projection of [r1, r2, r1 x r2], translation t.
    """
    H = homography_dlt(object_xy, image_xy)
    h1, h2, h3 = H[:, 0], H[:, 1], H[:, 2]
    s = 2.0 / (np.linalg.norm(h1) + np.linalg.norm(h2))
    if h3[2] * s < 0:  # the object lies in front of the camera: t_z > 0
        s = -s
    r1, r2, t = s * h1, s * h2, s * h3
    R = closest_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def rotation_angle(R_a: ArrayLike, R_b: ArrayLike) -> float:
    """Angle [rad] of the relative rotation R_a^T R_b (atan2 form: accurate near 0 as well)."""
    M = np.asarray(R_a, dtype=float).T @ np.asarray(R_b, dtype=float)
    w = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    return float(np.arctan2(0.5 * np.linalg.norm(w), 0.5 * (np.trace(M) - 1.0)))


def refine_pose(T_cam_obj: ArrayLike, object_points: ArrayLike, image_xy: ArrayLike,
                iterations: int = 20, tol: float = 1e-12) -> FloatArray:
    """Gauss-Newton refinement of T_cam_obj on the reprojection error of normalised points.

    The 6-DOF form of the inverse-image-Jacobian estimator of 003 Problem 10.4: a virtual camera
    moves with the twist xi = -L^+ (s(T) - s) (L the stacked point interaction matrix, 002
    eq. (166)), which is a Gauss-Newton step on ||s(T) - s||^2; with unit gain and step it
    converges quadratically to the reprojection-error minimum.

    Args:
        T_cam_obj: initial 4x4 estimate.
        object_points: (n, 3) points in the object frame [m], n >= 3 (4 for a unique answer).
        image_xy: (n, 2) measured normalised image points.
    """
    T = np.asarray(T_cam_obj, dtype=float).copy()
    Po = np.atleast_2d(np.asarray(object_points, dtype=float))
    s = np.asarray(image_xy, dtype=float).reshape(-1)
    for _ in range(iterations):
        Pc = transform_points(T, Po)
        e = project_normalized(Pc).reshape(-1) - s
        xi = -np.linalg.pinv(points_matrix(project_normalized(Pc), Pc[:, 2])) @ e
        T = np.linalg.inv(integrate_pose(np.eye(4), xi, 1.0)) @ T  # camera moved by xi: T_c'o = T_c'c T_co
        if float(np.linalg.norm(xi)) < tol:
            break
    return T


# --- iterative estimation with the inverse image Jacobian (003 Problems 10.4, 10.5) -------------------

FEATURE_KINDS = ("points", "segment")


def features_of_pose4(x: ArrayLike, object_points: ArrayLike, kind: str = "points") -> FloatArray:
    """Features s(x) of object points seen from the 4-DOF relative pose x = [x, y, z, alpha].

    ``points``: [x1, y1, x2, y2, ...] (normalised); ``segment``: [x_m, y_m, L, alpha] of P1 P2.
    """
    P = transform_points(pose4(np.asarray(x, dtype=float)), object_points)
    xy = project_normalized(np.atleast_2d(P))
    if kind == "points":
        return xy.reshape(-1)
    if kind == "segment":
        return segment_features(xy[0], xy[1])
    raise ValueError(f"feature kind {kind!r} is not one of {list(FEATURE_KINDS)}")


def jacobian_of_pose4(x: ArrayLike, object_points: ArrayLike, kind: str = "points") -> FloatArray:
    """Analytic Jacobian J_as = ds/dx of :func:`features_of_pose4` (shape (len(s), 4)).

    With P_i = o + R_z(alpha) p_i: dP_i/do = I, dP_i/dalpha = e_z x (R_z p_i); and
    d(X/Z, Y/Z)/dP = [[1/Z, 0, -X/Z^2], [0, 1/Z, -Y/Z^2]].
    """
    xv = np.asarray(x, dtype=float)
    po = np.atleast_2d(np.asarray(object_points, dtype=float))
    Rp = po @ rot_z(float(xv[3])).T
    P = Rp + xv[:3]
    rows = []
    for Pi, Rpi in zip(P, Rp):
        X, Y, Z = Pi
        dproj = np.array([[1.0 / Z, 0.0, -X / Z ** 2], [0.0, 1.0 / Z, -Y / Z ** 2]])
        dP = np.column_stack([np.eye(3), [-Rpi[1], Rpi[0], 0.0]])
        rows.append(dproj @ dP)
    Jp = np.vstack(rows)
    if kind == "points":
        return Jp
    if kind == "segment":
        xy = project_normalized(P[:2])
        out: FloatArray = segment_features_jacobian(xy[0], xy[1]) @ Jp[:4]
        return out
    raise ValueError(f"feature kind {kind!r} is not one of {list(FEATURE_KINDS)}")


@dataclass
class IterativePoseEstimator:
    """Pose estimation with the inverse image Jacobian (003 Problems 10.4 and 10.5).

    x_hat_{k+1} = x_hat_k + T_s K_s J_as^-1(x_hat_k) (s - s(x_hat_k))   (Euler, step T_s)

    Attributes:
        object_points: (2, 3) P1, P2 in the object frame [m] (two points give 4 features for 4 unknowns).
        kind: ``points`` or ``segment``.
        gain: K_s (scalar times I_4) [1/s].
        dt: T_s [s].
        x_hat: current estimate [x, y, z, alpha] [m, rad].
    """

    object_points: FloatArray
    x_hat: FloatArray
    kind: str = "points"
    gain: float = 160.0
    dt: float = 1e-3
    iterations: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self.object_points = np.atleast_2d(np.asarray(self.object_points, dtype=float))
        self.x_hat = np.asarray(self.x_hat, dtype=float).copy()
        if self.kind not in FEATURE_KINDS:
            raise ValueError(f"feature kind {self.kind!r} is not one of {list(FEATURE_KINDS)}")
        if self.object_points.shape != (2, 3) or self.x_hat.shape != (4,):
            raise ValueError("need two object points (2, 3) and a 4-DOF estimate (4,)")
        if not (self.gain > 0 and self.dt > 0 and self.gain * self.dt < 2.0):
            raise ValueError(f"need K_s > 0, T_s > 0 and K_s T_s < 2 (stable Euler), got {self.gain}, {self.dt}")

    def error(self, s: ArrayLike) -> FloatArray:
        """Feature error s - s(x_hat)."""
        out: FloatArray = np.asarray(s, dtype=float) - features_of_pose4(self.x_hat, self.object_points, self.kind)
        return out

    def step(self, s: ArrayLike) -> FloatArray:
        """One Euler step towards the measured features ``s``; returns the new x_hat."""
        e = self.error(s)
        J = jacobian_of_pose4(self.x_hat, self.object_points, self.kind)
        self.x_hat = self.x_hat + self.dt * self.gain * np.linalg.solve(J, e)
        self.iterations += 1
        return self.x_hat.copy()

    def run(self, s: ArrayLike, n: int) -> FloatArray:
        """``n`` steps; returns the history of ||s - s(x_hat)|| (n + 1 values, the first before any step)."""
        hist = [float(np.linalg.norm(self.error(s)))]
        for _ in range(n):
            self.step(s)
            hist.append(float(np.linalg.norm(self.error(s))))
        return np.array(hist)


# --- discs: the image centroid of a projected disc is not the projection of its centre ------------------

def disc_image_centroids(T_cam_obj: ArrayLike, centres_xy: ArrayLike, radius: float, samples: int = 720) -> FloatArray:
    """Normalised image centroids of coplanar discs (object z = 0) seen from T_cam_obj.

    A circle projects to an ellipse whose centre is not the image of the circle's centre (the
    perspective bias of a blob centroid, zero only for a fronto-parallel disc). The area centroid
    of the projected outline (a polygon of ``samples`` vertices, shoelace formula) gives what a
    blob detector measures.
    """
    T = np.asarray(T_cam_obj, dtype=float)
    a = np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
    out = []
    for cx, cy in np.atleast_2d(np.asarray(centres_xy, dtype=float)):
        ring = np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a), np.zeros(samples)])
        p = project_normalized(transform_points(T, ring))
        x, y = p[:, 0], p[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cr = x * yn - xn * y
        A = 0.5 * cr.sum()
        out.append([((x + xn) * cr).sum() / (6.0 * A), ((y + yn) * cr).sum() / (6.0 * A)])
    return np.array(out)


def pose_from_discs(object_xy: ArrayLike, image_xy: ArrayLike, radius: float, iterations: int = 3) -> FloatArray:
    """Pose T_cam_obj from the measured image centroids of n >= 4 coplanar discs of known radius.

    The analytic estimate (:func:`pose_from_coplanar_points`, refined by :func:`refine_pose`) is
    repeated on centroids corrected by the perspective bias that the current estimate predicts
    (:func:`disc_image_centroids` minus the projected centres); each pass removes most of the
    remaining bias.
    """
    obj_xy = np.atleast_2d(np.asarray(object_xy, dtype=float))
    obj = np.column_stack([obj_xy, np.zeros(len(obj_xy))])
    meas = np.asarray(image_xy, dtype=float)
    T = refine_pose(pose_from_coplanar_points(obj_xy, meas), obj, meas)
    for _ in range(iterations if radius > 0 else 0):
        bias = disc_image_centroids(T, obj_xy, radius) - project_normalized(transform_points(T, obj))
        T = refine_pose(T, obj, meas - bias)
    return T
