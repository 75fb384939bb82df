"""Camera model: thin lens, pinhole projection and its inverse, normalised and pixel coordinates.

Frames: points are given in the camera *optical* frame (z along the viewing axis, x to the right
of the image, y down the image), as in ``rc2_sim.camera`` and ROS CameraInfo.

* Thin lens (002 eq. (160)): 1/Z + 1/z = 1/lambda, Z the object distance, z the image distance.
* Pinhole (002 eqs. (161)-(162)): the image-plane point of P = (X, Y, Z) is (lambda X/Z, lambda Y/Z).
  With lambda = 1 these are the *normalised* coordinates x = X/Z, y = Y/Z.
* Image scaling: a sensor with pixel pitch (s_u, s_v) [m/pixel] and principal point (c_x, c_y)
  [pixels] turns the metric image-plane point into pixels, u = (lambda / s_u) x + c_x,
  v = (lambda / s_v) y + c_y; the focal lengths in pixels are f_x = lambda / s_u, f_y = lambda / s_v,
  and K = [[f_x, 0, c_x], [0, f_y, c_y], [0, 0, 1]] is CameraInfo's ``k`` (row-major).
* Resizing an image by (a_u, a_v) (pixel centres at integers, OpenCV/ROS convention) gives
  f_x' = a_u f_x, c_x' = a_u (c_x + 1/2) - 1/2, and likewise for v.

References:
    002 §19.1.1-19.1.2, eqs. (160)-(162).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def thin_lens_image_distance(Z: float, focal_length: float) -> float:
    """Image distance z of an object at distance Z from a thin lens of focal length lambda [m].

    1/Z + 1/z = 1/lambda (002 eq. (160)), so z = lambda Z / (Z - lambda); z -> lambda as Z -> inf,
    which is why the pinhole model puts the image plane at the focal length.

    Raises:
        ValueError: Z <= lambda (no real image) or non-positive arguments.
    """
    if not (focal_length > 0 and Z > focal_length):
        raise ValueError(f"thin lens needs Z > lambda > 0, got Z={Z}, lambda={focal_length}")
    return focal_length * Z / (Z - focal_length)


def thin_lens_object_distance(z: float, focal_length: float) -> float:
    """Inverse of :func:`thin_lens_image_distance`: Z = lambda z / (z - lambda) (002 eq. (160))."""
    return thin_lens_image_distance(z, focal_length)


@dataclass(frozen=True)
class Intrinsics:
    """Ideal pinhole intrinsics (no distortion), in pixels.

    Attributes:
        fx, fy: focal lengths [pixels].
        cx, cy: principal point [pixels] (pixel centres at integer coordinates).
        width, height: image size [pixels] (0 = unknown).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int = 0
    height: int = 0

    def __post_init__(self) -> None:
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"intrinsics must be finite, got fx={self.fx}, fy={self.fy}, cx={self.cx}, cy={self.cy}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths fx={self.fx}, fy={self.fy} must be > 0")
        if self.width < 0 or self.height < 0:
            raise ValueError(f"image size {self.width}x{self.height} must be >= 0")

    @classmethod
    def from_K(cls, K: ArrayLike, width: int = 0, height: int = 0) -> Intrinsics:
        """From a 3x3 intrinsic matrix or CameraInfo's row-major ``k`` (9 numbers).

        Raises:
            ValueError: wrong size, skew or a last row other than (0, 0, 1).
        """
        k = np.asarray(K, dtype=float).reshape(-1)
        if k.size != 9:
            raise ValueError(f"K must have 9 entries, got {k.size}")
        M = k.reshape(3, 3)
        if not np.all(np.isfinite(M)):
            raise ValueError("K must be finite")
        if abs(M[0, 1]) > 1e-9 or abs(M[1, 0]) > 1e-9 or not np.allclose(M[2], [0.0, 0.0, 1.0]):
            raise ValueError(f"K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got {M.tolist()}")
        return cls(float(M[0, 0]), float(M[1, 1]), float(M[0, 2]), float(M[1, 2]), width, height)

    @classmethod
    def from_sensor(cls, focal_length_m: float, pixel_size_m: tuple[float, float], cx: float, cy: float,
                    width: int = 0, height: int = 0) -> Intrinsics:
        """From a lens focal length lambda [m] and a pixel pitch (s_u, s_v) [m/pixel]: f = lambda / s."""
        su, sv = pixel_size_m
        if not (focal_length_m > 0 and su > 0 and sv > 0):
            raise ValueError(f"focal length {focal_length_m} and pixel size {pixel_size_m} must be > 0")
        return cls(focal_length_m / su, focal_length_m / sv, cx, cy, width, height)

    @property
    def K(self) -> FloatArray:
        """3x3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, a_u: float, a_v: float | None = None) -> Intrinsics:
        """Intrinsics of the image resized by (a_u, a_v) (a_v = a_u if omitted)."""
        av = a_u if a_v is None else a_v
        if not (a_u > 0 and av > 0):
            raise ValueError(f"scale factors must be > 0, got {a_u}, {av}")
        return Intrinsics(a_u * self.fx, av * self.fy, a_u * (self.cx + 0.5) - 0.5, av * (self.cy + 0.5) - 0.5,
                          round(a_u * self.width), round(av * self.height))

    # --- coordinates -------------------------------------------------------------------------------

    def to_normalized(self, uv: ArrayLike) -> FloatArray:
        """Pixels (u, v), shape (2,) or (N, 2) -> normalised coordinates (x, y) = ((u-cx)/fx, (v-cy)/fy)."""
        p = np.asarray(uv, dtype=float)
        out: FloatArray = (p - np.array([self.cx, self.cy])) / np.array([self.fx, self.fy])
        return out

    def to_pixels(self, xy: ArrayLike) -> FloatArray:
        """Normalised (x, y), shape (2,) or (N, 2) -> pixels (u, v) = (fx x + cx, fy y + cy)."""
        p = np.asarray(xy, dtype=float)
        out: FloatArray = p * np.array([self.fx, self.fy]) + np.array([self.cx, self.cy])
        return out

    def project(self, p_cam: ArrayLike) -> FloatArray:
        """Points in the optical frame [m], shape (3,) or (N, 3), z > 0 -> pixels, shape (2,) or (N, 2).

        Raises:
            ValueError: a point with z <= 0 (behind the camera).
        """
        return self.to_pixels(project_normalized(p_cam))

    def backproject(self, uv: ArrayLike, Z: ArrayLike) -> FloatArray:
        """Inverse pinhole: pixels (u, v) and depths Z [m] -> points (X, Y, Z) in the optical frame."""
        xy = np.atleast_2d(self.to_normalized(uv))
        z = np.broadcast_to(np.asarray(Z, dtype=float), (xy.shape[0],))
        P = np.column_stack([xy[:, 0] * z, xy[:, 1] * z, z])
        return P[0] if np.ndim(uv) == 1 else P

    def in_image(self, uv: ArrayLike, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether pixels lie inside the image (needs width/height), ``margin`` pixels from its border."""
        p = np.atleast_2d(np.asarray(uv, dtype=float))
        ok = ((p[:, 0] >= margin - 0.5) & (p[:, 0] <= self.width - 0.5 - margin)
              & (p[:, 1] >= margin - 0.5) & (p[:, 1] <= self.height - 0.5 - margin))
        return ok


def project_normalized(p_cam: ArrayLike, focal_length: float = 1.0) -> FloatArray:
    """Pinhole projection (002 eqs. (161)-(162)): (X, Y, Z) -> (lambda X/Z, lambda Y/Z).

    Args:
        p_cam: shape (3,) or (N, 3) [m], Z > 0.
        focal_length: lambda (1 = normalised coordinates).

    Raises:
        ValueError: a point with Z <= 0.
    """
    p = np.atleast_2d(np.asarray(p_cam, dtype=float))
    if p.shape[1] != 3:
        raise ValueError(f"points must have 3 coordinates, got shape {np.shape(p_cam)}")
    if np.any(~(p[:, 2] > 0)):
        raise ValueError("points must lie in front of the camera (Z > 0)")
    xy: FloatArray = focal_length * p[:, :2] / p[:, 2:3]
    return xy[0] if np.ndim(p_cam) == 1 else xy


def transform_points(T: ArrayLike, p: ArrayLike) -> FloatArray:
    """Apply a 4x4 homogeneous transform to points of shape (3,) or (N, 3)."""
    M = np.asarray(T, dtype=float)
    P = np.atleast_2d(np.asarray(p, dtype=float))
    out: FloatArray = P @ M[:3, :3].T + M[:3, 3]
    return out[0] if np.ndim(p) == 1 else out


def rot_z(a: float) -> FloatArray:
    """Rotation about z by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pose4(x: Sequence[float] | FloatArray) -> FloatArray:
    """4x4 transform of a 4-DOF pose [x, y, z, alpha] (translation and rotation alpha about z).

    This is the parametrisation of 003 Problems 10.4-10.8 (SCARA camera looking along its z axis).
    """
    T = np.eye(4)
    T[:3, :3] = rot_z(float(x[3]))
    T[:3, 3] = np.asarray(x[:3], dtype=float)
    return T
