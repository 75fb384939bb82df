"""Camera of the simulator: pinhole model (002 §19.1.2, eqs. (161)-(162)) and pybullet rendering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_core.robots import load_robot_spec
from rc2_sim.camera import PinholeCamera, pose_matrix, rpy_to_matrix
from rc2_sim.physics import Obstacle, Simulation

# A rasterised edge covers the pixels whose centres fall inside the projected outline, so the
# extreme lit pixel lies within one pixel of the projected corner.
EDGE_TOL_PX = 1.0
# Depth of the box's front face from the depth buffer: 24-bit depth buffer at near=0.05, far=20 m
# resolves about 1 mm at 2 m; 5 mm covers it.
DEPTH_TOL_M = 5e-3

# Optical frame looking along world +y from y = -2: x right = world +x, y down = world -z.
CAM_XYZ = (0.0, -2.0, 0.0)
CAM_RPY = (-math.pi / 2, 0.0, 0.0)


def test_projection_of_the_optical_axis_and_a_known_point() -> None:
    cam = PinholeCamera(width=320, height=240, fx=300.0, fy=310.0, cx=160.0, cy=120.0)
    np.testing.assert_allclose(cam.project(np.array([0.0, 0.0, 2.0])), [160.0, 120.0])
    # u = fx X / Z + cx, v = fy Y / Z + cy  (002 eqs. (161)-(162) with pixel units)
    np.testing.assert_allclose(cam.project(np.array([0.2, -0.1, 2.0])), [160 + 300 * 0.1, 120 - 310 * 0.05])


def test_rpy_matrix_is_a_rotation_and_matches_the_optical_convention() -> None:
    R = rpy_to_matrix(CAM_RPY)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [1, 0, 0], atol=1e-12)  # image x = world +x
    np.testing.assert_allclose(R[:, 1], [0, 0, -1], atol=1e-12)  # image y (down) = world -z
    np.testing.assert_allclose(R[:, 2], [0, 1, 0], atol=1e-12)  # viewing axis = world +y


CAMERAS = [
    PinholeCamera(width=160, height=120, fx=150.0, fy=150.0, cx=80.0, cy=60.0),
    PinholeCamera(width=200, height=90, fx=180.0, fy=120.0, cx=90.5, cy=50.0),  # off-centre, non-square
]


@pytest.mark.parametrize("cam", CAMERAS)
@pytest.mark.parametrize("box_xz", [(0.0, 0.0), (0.4, 0.2), (-0.3, -0.25)])
def test_box_in_front_of_the_camera_appears_where_the_pinhole_model_puts_it(
        box_xz: tuple[float, float], cam: PinholeCamera) -> None:
    x, z = box_xz
    size = 0.1
    box = Obstacle("target", "box", (x, 0.0, z), size=(size, size, size), rgba=(1.0, 0.0, 0.0, 1.0))
    with Simulation(load_robot_spec("pendulum").urdf_path, obstacles=[box]) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))  # rod along -x at z = 0, clear of the boxes' outlines
        T = pose_matrix(CAM_XYZ, CAM_RPY)
        rgb, depth = sim.render(cam, T)
    assert rgb.shape == (cam.height, cam.width, 3) and rgb.dtype == np.uint8
    r, g, b = (rgb[:, :, i].astype(int) for i in range(3))
    red = (r > 2 * (g + b)) & (r > 20)  # every face of the red box, lit or in shade
    assert red.sum() > 20, "box not visible"
    vs, us = np.nonzero(red)
    # the silhouette spans the projections of the box's 8 corners (pixel centres at integers)
    corners = np.array([[x + sx * size / 2, sy * size / 2, z + sz * size / 2]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    uv = cam.project_world(T, corners)
    assert abs(us.min() - uv[:, 0].min()) <= EDGE_TOL_PX and abs(us.max() - uv[:, 0].max()) <= EDGE_TOL_PX
    assert abs(vs.min() - uv[:, 1].min()) <= EDGE_TOL_PX and abs(vs.max() - uv[:, 1].max()) <= EDGE_TOL_PX
    # depth at the projected centre of the front face is the distance to that face
    u_c, v_c = cam.project_world(T, np.array([x, -size / 2, z]))
    assert abs(float(depth[round(v_c), round(u_c)]) - (2.0 - size / 2)) < DEPTH_TOL_M


def test_camera_on_a_link_moves_with_it() -> None:
    with Simulation(load_robot_spec("planar_2r").urdf_path) as sim:
        sim.reset(np.array([0.0, 0.0]), np.zeros(2))
        T0 = sim.camera_pose("tip", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        sim.reset(np.array([math.pi / 2, 0.0]), np.zeros(2))
        T1 = sim.camera_pose("tip", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(T0[:3, 3], [1.6, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(T1[:3, 3], [0.0, 0.0, 1.6], atol=1e-9)  # q1 = +90 deg: arm along +z (CCW)


def test_bad_intrinsics_are_refused() -> None:
    with pytest.raises(ValueError, match="focal"):
        PinholeCamera(fx=0.0)
    with pytest.raises(ValueError, match="near"):
        PinholeCamera(near=1.0, far=0.5)
