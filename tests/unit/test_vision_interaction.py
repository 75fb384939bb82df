"""Interaction matrices (002 eqs. (164)-(170)) against the numerical derivative of the projection.

Oracle: move a free-flying camera by each unit twist for +-eps (SE(3) exponential), re-project the
fixed world points, central difference. The image Jacobian through the SCARA arm is checked the
same way against finite differences of the forward kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_sim.camera import pose_matrix
from rc2_vision import interaction as ia
from rc2_vision.camera_model import Intrinsics, project_normalized, transform_points
from rc2_vision.control import integrate_pose

# Central differences with eps = 1e-6: truncation ~ eps^2 |s'''| ~ 1e-12, round-off ~ 1e-16 / eps ~
# 1e-10 (pixel features are ~300x larger, hence their own relative check); issue 13's 1e-6.
DERIV_TOL = 1e-6
EPS = 1e-6

RNG = np.random.default_rng(13)
T_WORLD_CAM = pose_matrix((0.1, -0.2, 0.05), (0.2, -0.1, 0.4))


def _world_points(n: int) -> np.ndarray:
    """n points 0.5-1.5 m in front of T_WORLD_CAM, within a +-25 degree cone."""
    p_cam = np.column_stack([RNG.uniform(-0.4, 0.4, n), RNG.uniform(-0.3, 0.3, n), RNG.uniform(0.5, 1.5, n)])
    return transform_points(T_WORLD_CAM, p_cam)


def _numeric(feature: Callable[[np.ndarray], np.ndarray], P_world: np.ndarray) -> np.ndarray:
    """d feature / d twist (camera axes) by central differences of camera motion."""
    cols = []
    for k in range(6):
        xi = np.zeros(6)
        xi[k] = 1.0
        sp = feature(transform_points(np.linalg.inv(integrate_pose(T_WORLD_CAM, xi, EPS)), P_world))
        sm = feature(transform_points(np.linalg.inv(integrate_pose(T_WORLD_CAM, xi, -EPS)), P_world))
        cols.append((sp - sm) / (2 * EPS))
    return np.column_stack(cols)


def _cam(P_world: np.ndarray) -> np.ndarray:
    return transform_points(np.linalg.inv(T_WORLD_CAM), P_world)


def test_point_matrix_is_the_derivative_of_the_normalised_projection() -> None:
    P = _world_points(5)
    Pc = _cam(P)
    L = ia.points_matrix(project_normalized(Pc), Pc[:, 2])
    np.testing.assert_allclose(L, _numeric(lambda p: project_normalized(p).reshape(-1), P), atol=DERIV_TOL)


def test_point_matrix_in_image_units_is_002_eq_166() -> None:
    """With f_x = f_y = lambda and c = 0 the pixel matrix is eq. (166) literally, in u, v, lambda."""
    lam, u, v, Z = 400.0, 35.0, -20.0, 0.8
    expected = np.array([
        [-lam / Z, 0.0, u / Z, u * v / lam, -(lam + u * u / lam), v],
        [0.0, -lam / Z, v / Z, lam + v * v / lam, -u * v / lam, -u],
    ])
    np.testing.assert_allclose(ia.pixel_points_matrix([[u, v]], [Z], lam, lam, 0.0, 0.0), expected, rtol=1e-12)


def test_pixel_points_matrix_is_the_derivative_of_the_pixel_projection() -> None:
    K = Intrinsics(fx=310.0, fy=290.0, cx=161.0, cy=118.5)
    P = _world_points(4)
    Pc = _cam(P)
    L = ia.pixel_points_matrix(K.project(Pc), Pc[:, 2], K.fx, K.fy, K.cx, K.cy)
    num = _numeric(lambda p: K.project(p).reshape(-1), P)
    np.testing.assert_allclose(L / 300.0, num / 300.0, atol=DERIV_TOL)  # compared in normalised units


def test_distance_matrix_is_002_eq_167_and_the_derivative() -> None:
    P = _world_points(2)
    Pc = _cam(P)
    xy = project_normalized(Pc)
    L = ia.distance_matrix(xy[0], xy[1], Pc[0, 2], Pc[1, 2])
    num = _numeric(lambda p: np.array([ia.distance(*project_normalized(p))]), P)
    np.testing.assert_allclose(L, num, atol=DERIV_TOL)


def test_segment_matrix_is_the_derivative_of_midpoint_length_angle() -> None:
    P = _world_points(2)
    Pc = _cam(P)
    xy = project_normalized(Pc)
    L = ia.segment_matrix(xy[0], xy[1], Pc[0, 2], Pc[1, 2])
    num = _numeric(lambda p: ia.segment_features(*project_normalized(p)), P)
    np.testing.assert_allclose(L, num, atol=DERIV_TOL)


@pytest.mark.parametrize("ij", [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (2, 1), (3, 0)])
def test_moment_matrix_is_the_derivative_of_the_point_moments(ij: tuple[int, int]) -> None:
    P = _world_points(6)
    Pc = _cam(P)
    L = ia.moment_matrix(project_normalized(Pc), Pc[:, 2], *ij)
    num = _numeric(lambda p: np.array([ia.point_moments(project_normalized(p), *ij)]), P)
    np.testing.assert_allclose(L, num, atol=DERIV_TOL)


def test_centroid_area_matrix_is_the_derivative_of_its_features() -> None:
    P = _world_points(4)
    Pc = _cam(P)
    L = ia.centroid_area_matrix(project_normalized(Pc), Pc[:, 2])
    num = _numeric(lambda p: ia.centroid_area_features(project_normalized(p)), P)
    np.testing.assert_allclose(L, num, atol=DERIV_TOL)


def test_line_matrix_is_the_derivative_of_rho_theta() -> None:
    # a 3-D line through P0 (camera frame) with direction d, and a plane through it away from the centre
    P0 = np.array([0.1, -0.05, 1.0])
    d = np.array([0.6, 0.8, 0.1]) / np.linalg.norm([0.6, 0.8, 0.1])
    w = np.array([0.0, 0.3, 1.0])
    n = np.cross(d, w)
    plane = (*n, -float(n @ P0))
    assert abs(plane[3]) > 0.05, "test plane must not pass through the optical centre"
    Pw = transform_points(T_WORLD_CAM, np.vstack([P0 - 0.2 * d, P0 + 0.2 * d]))
    rho, theta = ia.line_features(*project_normalized(np.vstack([P0 - 0.2 * d, P0 + 0.2 * d])))
    L = ia.line_matrix(rho, theta, plane)
    num = _numeric(lambda p: ia.line_features(*project_normalized(p)), Pw)
    np.testing.assert_allclose(L, num, atol=DERIV_TOL)


def test_stack_and_bad_input() -> None:
    L = ia.stack(ia.point_matrix(0.1, 0.2, 1.0), ia.distance_matrix([0, 0], [0.1, 0], 1.0, 1.2))
    assert L.shape == (3, 6)
    with pytest.raises(ValueError):
        ia.point_matrix(0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        ia.points_matrix([[0.0, 0.0]], [-1.0])
    with pytest.raises(ValueError):
        ia.distance_matrix([0.1, 0.1], [0.1, 0.1], 1.0, 1.0)


def test_image_jacobian_through_the_scara_arm_is_the_derivative_over_q() -> None:
    """J = L J_c(q) (002 eq. (170)) with a camera offset from scara's tool frame."""
    model = RobotModel.from_robot("scara")
    q = np.array([0.3, -0.6, 0.05, 0.4])
    T_tool_cam = pose_matrix((0.02, -0.01, 0.03), (0.05, -0.03, 0.2))
    T_wc = model.fk(q, "tool") @ T_tool_cam
    P = transform_points(T_wc, np.array([[0.05, 0.04, 0.6], [-0.06, 0.03, 0.5], [0.0, -0.05, 0.7]]))

    def s_of_q(qq: np.ndarray) -> np.ndarray:
        Twc = model.fk(qq, "tool") @ T_tool_cam
        return project_normalized(transform_points(np.linalg.inv(Twc), P)).reshape(-1)

    Pc = transform_points(np.linalg.inv(T_wc), P)
    Jc = ia.camera_jacobian(model.jacobian(q, "tool"), model.fk(q, "tool"), T_tool_cam)
    J = ia.image_jacobian(ia.points_matrix(project_normalized(Pc), Pc[:, 2]), Jc)
    num = np.column_stack([(s_of_q(q + EPS * e) - s_of_q(q - EPS * e)) / (2 * EPS) for e in np.eye(4)])
    np.testing.assert_allclose(J, num, atol=DERIV_TOL)


def test_eye_to_hand_image_jacobian_is_the_derivative_over_q() -> None:
    """Fixed camera, target on scara's tool: s_dot = L J_eq(q) qd with J_eq = fixed_camera_jacobian."""
    model = RobotModel.from_robot("scara")
    q = np.array([0.3, -0.6, 0.05, 0.4])
    T_wc = pose_matrix((1.1, 0.7, -0.1), (0.05, 0.03, 0.3))  # below the tool, looking up (optical z ~ world +z)
    T_tool_target = pose_matrix((0.01, -0.02, 0.01), (0.02, 0.0, 0.1))
    P_target = np.array([[0.05, 0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0], [0.05, -0.05, 0.0]])

    def s_of_q(qq: np.ndarray) -> np.ndarray:
        P = transform_points(model.fk(qq, "tool") @ T_tool_target, P_target)
        return project_normalized(transform_points(np.linalg.inv(T_wc), P)).reshape(-1)

    Pc = transform_points(np.linalg.inv(T_wc) @ model.fk(q, "tool") @ T_tool_target, P_target)
    assert np.all(Pc[:, 2] > 0.3)  # in front of the camera
    Jeq = ia.fixed_camera_jacobian(model.jacobian(q, "tool"), model.fk(q, "tool"), T_wc)
    J = ia.image_jacobian(ia.points_matrix(project_normalized(Pc), Pc[:, 2]), Jeq)
    num = np.column_stack([(s_of_q(q + EPS * e) - s_of_q(q - EPS * e)) / (2 * EPS) for e in np.eye(4)])
    np.testing.assert_allclose(J, num, atol=DERIV_TOL)


def test_twist_transform_is_the_adjoint() -> None:
    """X(T_a_b) maps b's body twist to a's: T_a_b exp(xi_b dt) T_a_b^-1 == exp(X xi_b dt)."""
    T_ab = pose_matrix((0.3, -0.2, 0.1), (0.4, 0.2, -0.7))
    xi = np.array([0.1, -0.2, 0.3, 0.5, -0.4, 0.2])
    dt = 1e-3
    lhs = T_ab @ integrate_pose(np.eye(4), xi, dt) @ np.linalg.inv(T_ab)
    rhs = integrate_pose(np.eye(4), ia.twist_transform(T_ab) @ xi, dt)
    np.testing.assert_allclose(lhs, rhs, atol=1e-12)
    assert math.isclose(float(np.linalg.det(ia.twist_transform(T_ab))), 1.0, rel_tol=1e-12)
