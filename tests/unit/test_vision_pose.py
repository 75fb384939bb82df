"""Camera model (002 eqs. (160)-(162)) and pose estimation (003 S10.1, Problems 10.4-10.5).

Oracles: closed forms (thin lens, pinhole), ground-truth poses, OpenCV's solvePnP (independent
implementation), and the manual's numbers for the iterative estimator: K_s = 160 I_4, T_s = 1 ms,
convergence in about 30 iterations to x_hat = [-0.1, 0.1, 0.6, -pi/3].
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_vision.camera_model import (
    Intrinsics,
    project_normalized,
    thin_lens_image_distance,
    thin_lens_object_distance,
    transform_points,
)
from rc2_vision.pose import (
    IterativePoseEstimator,
    closest_rotation,
    features_of_pose4,
    jacobian_of_pose4,
    pose_from_coplanar_points,
    refine_pose,
    rotation_angle,
)

# Noiseless synthetic points: the DLT's SVD and the Procrustes step are exact up to round-off.
EXACT_POSE_TOL = 1e-9
# Noisy points (0.2 px rms at f = 300 px): refined by Gauss-Newton, our estimate and solvePnP's
# Levenberg-Marquardt minimise the same reprojection error and stop at the same minimum;
# solvePnP's stopping tolerance leaves it up to ~1e-5 rad short of it (our cost is checked to be no
# larger). Unrefined, the homography estimate of a 50-pixel square differs by degrees: its rotation
# is badly conditioned, which is why the refinement exists.
PNP_AGREE_M = 1e-5
PNP_AGREE_RAD = 1e-4
# Noise moves the minimum itself away from the truth: ~2 mm and a few degrees for this small square.
NOISY_TRUTH_M = 5e-3

OBJECT_XY = np.array([[0.05, 0.05], [-0.05, 0.05], [-0.05, -0.05], [0.05, -0.05]])
X_MANUAL = np.array([-0.1, 0.1, 0.6, -math.pi / 3])  # 003 Problems 10.4-10.5, estimated pose x_hat_{c,o}
X0_ESTIMATE = np.array([0.0, 0.0, 1.0, 0.0])  # initial estimate (the object 1 m straight ahead)
P1P2 = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])  # the segment P1 P2 of the object [m]


def test_thin_lens_relation_002_eq_160() -> None:
    lam = 0.008
    for Z in (0.05, 0.5, 5.0, 500.0):
        z = thin_lens_image_distance(Z, lam)
        assert math.isclose(1 / Z + 1 / z, 1 / lam, rel_tol=1e-12)
        assert math.isclose(thin_lens_object_distance(z, lam), Z, rel_tol=1e-9)
    assert math.isclose(thin_lens_image_distance(1e9, lam), lam, rel_tol=1e-6)  # the pinhole limit
    with pytest.raises(ValueError):
        thin_lens_image_distance(lam / 2, lam)


def test_pinhole_intrinsics_match_the_simulator_camera_and_invert() -> None:
    sim_cam = PinholeCamera(width=320, height=240, fx=300.0, fy=280.0, cx=161.0, cy=119.0)
    K = Intrinsics.from_K(sim_cam.K.reshape(-1).tolist(), 320, 240)  # CameraInfo k is row-major
    P = np.array([[0.1, -0.2, 1.0], [-0.3, 0.05, 2.5]])
    np.testing.assert_allclose(K.project(P), sim_cam.project(P), rtol=1e-14)
    np.testing.assert_allclose(K.backproject(K.project(P), P[:, 2]), P, rtol=1e-12)
    np.testing.assert_allclose(K.to_pixels(K.to_normalized([[10.0, 20.0]])), [[10.0, 20.0]], rtol=1e-14)
    # 002 eqs. (161)-(162): lambda X / Z with lambda = 1 are the normalised coordinates
    np.testing.assert_allclose(K.to_normalized(K.project(P)), P[:, :2] / P[:, 2:], rtol=1e-12)
    # sensor form: lambda = 4 mm, 10 um pixels -> f = 400 px
    assert Intrinsics.from_sensor(4e-3, (1e-5, 1e-5), 160.0, 120.0).fx == pytest.approx(400.0)
    with pytest.raises(ValueError):
        Intrinsics.from_K([[300, 1, 160], [0, 300, 120], [0, 0, 1]])  # skew
    with pytest.raises(ValueError):
        K.project(np.array([0.0, 0.0, -1.0]))


def test_image_scaling_matches_opencv_resize() -> None:
    """A bright pixel block resized by cv2 (area) lands where the scaled intrinsics put it."""
    K = Intrinsics(300.0, 300.0, 159.5, 119.5, 320, 240)
    img = np.zeros((240, 320), np.float32)
    img[100:104, 200:204] = 1.0  # centroid (201.5, 101.5)
    small = cv2.resize(img, (160, 120), interpolation=cv2.INTER_AREA)
    m = cv2.moments(small)
    Ks = K.scaled(0.5)
    uv_small = Ks.to_pixels(K.to_normalized([201.5, 101.5]))
    np.testing.assert_allclose([m["m10"] / m["m00"], m["m01"] / m["m00"]], uv_small, atol=1e-6)
    assert (Ks.width, Ks.height) == (160, 120)


def _T_cam_obj() -> np.ndarray:
    return pose_matrix((0.04, -0.03, 0.6), (0.25, -0.15, 0.7))


def _image_xy(T_cam_obj: np.ndarray) -> np.ndarray:
    P = transform_points(T_cam_obj, np.column_stack([OBJECT_XY, np.zeros(4)]))
    return project_normalized(P)


def test_closest_rotation_is_a_rotation_and_fixes_rotations() -> None:
    R = _T_cam_obj()[:3, :3]
    np.testing.assert_allclose(closest_rotation(R), R, atol=1e-14)
    Rn = closest_rotation(R + 0.05 * np.random.default_rng(1).standard_normal((3, 3)))
    np.testing.assert_allclose(Rn @ Rn.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(Rn) == pytest.approx(1.0)


def test_pose_from_four_coplanar_points_is_exact_on_noiseless_points() -> None:
    T = _T_cam_obj()
    T_hat = pose_from_coplanar_points(OBJECT_XY, _image_xy(T))
    np.testing.assert_allclose(T_hat[:3, 3], T[:3, 3], atol=EXACT_POSE_TOL)
    assert rotation_angle(T_hat[:3, :3], T[:3, :3]) < EXACT_POSE_TOL


def test_pose_from_coplanar_points_agrees_with_opencv_solvepnp_on_noisy_points() -> None:
    T = _T_cam_obj()
    f = 300.0
    rng = np.random.default_rng(7)
    for _ in range(5):
        xy = _image_xy(T) + rng.normal(0.0, 0.2 / f, (4, 2))
        obj = np.column_stack([OBJECT_XY, np.zeros(4)])
        T_hat = refine_pose(pose_from_coplanar_points(OBJECT_XY, xy), obj, xy)
        ok, rvec, tvec = cv2.solvePnP(obj, xy, np.eye(3), None, flags=cv2.SOLVEPNP_ITERATIVE)
        assert ok
        R_cv, _ = cv2.Rodrigues(rvec)
        assert np.linalg.norm(T_hat[:3, 3] - tvec.ravel()) < PNP_AGREE_M
        assert rotation_angle(T_hat[:3, :3], R_cv) < PNP_AGREE_RAD
        # and both are near the truth
        assert np.linalg.norm(T_hat[:3, 3] - T[:3, 3]) < NOISY_TRUTH_M
        T_cv = np.eye(4)
        T_cv[:3, :3], T_cv[:3, 3] = R_cv, tvec.ravel()
        cost = [float(np.sum((project_normalized(transform_points(Tx, obj)) - xy) ** 2)) for Tx in (T_hat, T_cv)]
        assert cost[0] <= cost[1] * (1 + 1e-9)


def test_pose4_jacobian_is_the_derivative_of_the_features() -> None:
    eps = 1e-7
    x = np.array([0.05, -0.02, 0.8, 0.4])
    for kind in ("points", "segment"):
        J = jacobian_of_pose4(x, P1P2, kind)
        num = np.column_stack([(features_of_pose4(x + eps * e, P1P2, kind)
                                - features_of_pose4(x - eps * e, P1P2, kind)) / (2 * eps) for e in np.eye(4)])
        np.testing.assert_allclose(J, num, atol=1e-7)


@pytest.mark.parametrize("kind", ["points", "segment"])
def test_iterative_estimation_003_problems_10_4_and_10_5(kind: str) -> None:
    """K_s = 160 I_4, T_s = 1 ms, Euler: about 30 iterations to x_hat = [-0.1, 0.1, 0.6, -pi/3].

    In the linear regime each step multiplies the error by (1 - K_s T_s) = 0.84 exactly (the
    Jacobian is inverted), so 30 iterations leave 0.84^30 = 0.5 % of it.
    """
    s = features_of_pose4(X_MANUAL, P1P2, kind)
    est = IterativePoseEstimator(P1P2, X0_ESTIMATE, kind=kind, gain=160.0, dt=1e-3)
    hist = est.run(s, 30)
    assert hist[30] < 0.01 * hist[0]  # "converges in about 30 iterations"
    assert hist[20] > 0.01 * hist[0]  # ... and not much sooner: the rate is K_s, not faster
    # the error contracts by 0.84 per step once it is small (linear regime)
    np.testing.assert_allclose(hist[26:31] / hist[25:30], 1.0 - 160.0 * 1e-3, rtol=0.05)
    est.run(s, 170)
    np.testing.assert_allclose(est.x_hat, X_MANUAL, atol=1e-9)
