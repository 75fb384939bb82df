"""Pinhole camera model and its rendering in pybullet.

Frames: the camera pose ``T_parent_cam`` is the pose of the *optical* frame (REP-103 camera
optical convention: z along the viewing axis, x to the right of the image, y down the image).
A point ``p_cam = (x, y, z)`` with ``z > 0`` projects to the pixel

    u = fx x / z + cx,    v = fy y / z + cy

(u along image columns, v along rows, origin at the top-left pixel corner's centre convention of
OpenCV/ROS CameraInfo). The same model gives pybullet's OpenGL view and projection matrices, so
that a rendered object appears where :meth:`PinholeCamera.project` puts it.

References:
    002 §19.1.2, eqs. (161)-(162) (pinhole model u = lambda X / Z, v = lambda Y / Z; here with
    pixel focal lengths fx, fy and principal point cx, cy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_sim._pybullet import pb


def rpy_to_matrix(rpy: tuple[float, float, float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """Roll-pitch-yaw (URDF convention, R = Rz(yaw) Ry(pitch) Rx(roll)) -> 3x3 rotation."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def pose_matrix(xyz: tuple[float, float, float] | NDArray[np.float64],
                rpy: tuple[float, float, float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """4x4 homogeneous transform from a translation [m] and URDF roll-pitch-yaw [rad]."""
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rpy)
    T[:3, 3] = np.asarray(xyz, dtype=float)
    return T


# OpenGL camera frame (x right, y up, looking along -z) from the optical frame (x right, y down, z forward).
_GL_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of an ideal pinhole camera (no distortion).

    Attributes:
        width, height: image size [pixels].
        fx, fy: focal lengths [pixels].
        cx, cy: principal point [pixels].
        near, far: clipping distances along the optical axis [m].
    """

    width: int = 320
    height: int = 240
    fx: float = 300.0
    fy: float = 300.0
    cx: float = 160.0
    cy: float = 120.0
    near: float = 0.05
    far: float = 20.0

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"camera size {self.width}x{self.height} must be at least 1x1")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"camera focal lengths fx={self.fx}, fy={self.fy} must be > 0")
        if not 0 < self.near < self.far:
            raise ValueError(f"camera clipping near={self.near}, far={self.far} needs 0 < near < far")

    @property
    def K(self) -> NDArray[np.float64]:
        """3x3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, p_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """Project points given in the optical frame to pixels.

        Args:
            p_cam: shape (3,) or (N, 3), points [m] with z > 0.

        Returns:
            shape (2,) or (N, 2): pixel coordinates (u, v).
        """
        p = np.atleast_2d(np.asarray(p_cam, dtype=float))
        uv = np.column_stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy])
        return uv[0] if np.ndim(p_cam) == 1 else uv

    def project_world(self, T_world_cam: NDArray[np.float64], p_world: NDArray[np.float64]) -> NDArray[np.float64]:
        """Project world points [m] (shape (3,) or (N, 3)) seen by a camera at pose ``T_world_cam``."""
        p = np.atleast_2d(np.asarray(p_world, dtype=float))
        T_cam_world = np.linalg.inv(T_world_cam)
        p_cam = p @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
        return self.project(p_cam[0] if np.ndim(p_world) == 1 else p_cam)

    def projection_matrix_gl(self) -> NDArray[np.float64]:
        """4x4 OpenGL projection matrix equivalent to the pinhole intrinsics.

        Maps the GL camera frame to clip space so that the pixel (u, v) of :meth:`project` (pixel centres
        at integer coordinates, v down) is where pybullet's renderer draws the point. The one-row offset
        in the v term matches how pybullet's TinyRenderer flips rows (measured in
        tests/unit/test_sim_camera.py: without it every object appears one row too high).
        """
        W, H, n, f = float(self.width), float(self.height), self.near, self.far
        P = np.zeros((4, 4))
        P[0, 0] = 2.0 * self.fx / W
        P[0, 2] = 1.0 - 2.0 * self.cx / W
        P[1, 1] = 2.0 * self.fy / H
        P[1, 2] = 2.0 * (self.cy + 1.0) / H - 1.0
        P[2, 2] = -(f + n) / (f - n)
        P[2, 3] = -2.0 * f * n / (f - n)
        P[3, 2] = -1.0
        return P

    @staticmethod
    def view_matrix_gl(T_world_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """4x4 OpenGL view matrix (world -> GL camera frame) of an optical frame at ``T_world_cam``."""
        view: NDArray[np.float64] = _GL_FROM_OPTICAL @ np.linalg.inv(T_world_cam)
        return view

    def depth_from_buffer(self, buf: NDArray[np.float64]) -> NDArray[np.float32]:
        """Convert an OpenGL depth buffer (values in [0, 1]) to metric depth z along the optical axis [m]."""
        n, f = self.near, self.far
        z = f * n / (f - (f - n) * np.asarray(buf, dtype=float))
        return z.astype(np.float32)

    def render(self, client: int, T_world_cam: NDArray[np.float64]) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Render the pybullet scene of ``client`` with the tiny (CPU) renderer.

        Args:
            client: pybullet physics client id.
            T_world_cam: 4x4 pose of the optical frame in the world.

        Returns:
            ``(rgb, depth)``: rgb uint8 array (H, W, 3); depth float32 (H, W) [m], ``far`` where empty.
        """
        view = self.view_matrix_gl(T_world_cam)
        proj = self.projection_matrix_gl()
        # pybullet takes column-major 4x4 matrices as flat lists of 16.
        _w, _h, rgba, depth, _seg = pb.getCameraImage(
            self.width, self.height,
            viewMatrix=view.T.reshape(-1).tolist(), projectionMatrix=proj.T.reshape(-1).tolist(),
            renderer=pb.ER_TINY_RENDERER, flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        z = self.depth_from_buffer(np.asarray(depth, dtype=float).reshape(self.height, self.width))
        return np.ascontiguousarray(rgb), z
