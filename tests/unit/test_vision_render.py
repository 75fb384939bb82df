"""Features and poses measured on images rendered by pybullet (rc2_sim.targets + rc2_vision.features).

Oracles: the pinhole model at the known world positions of the discs, the target's known pose,
and the closed-form moments of synthetic shapes drawn by OpenCV.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from rc2_core.robots import load_robot_spec
from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_sim.physics import Simulation
from rc2_sim.targets import PlanarTarget
from rc2_vision.camera_model import Intrinsics
from rc2_vision.features import (
    BlobDetector,
    check_rgb8,
    colours_from_rgba,
    image_moments,
    match_to_previous,
    order_by_angle,
)
from rc2_vision.pose import disc_image_centroids, pose_from_discs, rotation_angle

# Issue 13's bound. Measured: <= 0.31 px on tilted discs, 0.02-0.06 px facing the camera; the rest
# is the perspective bias of a disc's centroid (up to 0.25 px here), removed by the pose estimator.
PROJECTION_TOL_PX = 0.5
# After the perspective-bias correction the centroid matches the projected outline's area centroid
# to ~0.07 px (rasterisation of 600-1400 pixel blobs); 0.15 px leaves a factor 2.
CENTROID_TOL_PX = 0.15
# Pose of a 0.16 m square of discs at 0.5 m, 640x480, f = 600 px, noiseless render (issue 13: 1 mm, 0.1 deg).
# Measured: <= 0.07 mm and 0.02 deg.
POSE_TOL_M = 1e-3
POSE_TOL_RAD = math.radians(0.1)

HALF = 0.08
RADIUS = 0.015
CAM = PinholeCamera(width=640, height=480, fx=600.0, fy=600.0, cx=320.0, cy=240.0)
T_WORLD_CAM = pose_matrix((2.0, 0.0, 0.5), (math.pi, 0.0, 0.0))  # 0.5 m above the plane z = 0, looking down
TARGET_RPY = [(0.0, 0.0, 0.3), (0.3, -0.2, 1.0), (-0.35, 0.25, -2.0)]


def _render(target: PlanarTarget, cam: PinholeCamera = CAM) -> np.ndarray:
    # the pendulum's rod (at the world origin) is turned along -x, 2 m away from the target
    with Simulation(load_robot_spec("pendulum").urdf_path, targets=[target]) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))
        rgb, _depth = sim.render(cam, T_WORLD_CAM)
    return rgb


def _target(rpy: tuple[float, float, float], position: tuple[float, float, float] = (2.05, 0.02, 0.0)) -> PlanarTarget:
    pts = ((HALF, HALF), (-HALF, HALF), (-HALF, -HALF), (HALF, -HALF))
    return PlanarTarget(position=position, rpy=rpy, points=pts, disc_radius=RADIUS, plate_size=(2.5 * HALF, 2.5 * HALF),
                        segment=(0, 1))


@pytest.mark.parametrize("rpy", TARGET_RPY)
def test_discs_appear_where_the_pinhole_model_projects_them(rpy: tuple[float, float, float]) -> None:
    target = _target(rpy)
    rgb = _render(target)
    uv = BlobDetector(colours_from_rgba(target.colours)).points(rgb)
    assert uv is not None, "a disc was not found"
    expected = CAM.project_world(T_WORLD_CAM, target.world_points())
    assert np.abs(uv - expected).max() < PROJECTION_TOL_PX
    # with the perspective bias of each disc predicted, the match is 3x tighter
    K = Intrinsics.from_K(CAM.K)
    T_cam_obj = np.linalg.inv(T_WORLD_CAM) @ target.T_world_target
    predicted = K.to_pixels(disc_image_centroids(T_cam_obj, np.array(target.points), RADIUS))
    assert np.abs(uv - predicted).max() < CENTROID_TOL_PX


def test_small_image_too() -> None:
    """320x240 at f = 300 px: the same discs are a quarter of the pixels and still within the bound."""
    cam = PinholeCamera(width=320, height=240, fx=300.0, fy=300.0, cx=160.0, cy=120.0)
    target = _target((0.2, 0.1, 0.5))
    uv = BlobDetector(colours_from_rgba(target.colours)).points(_render(target, cam))
    assert uv is not None
    assert np.abs(uv - cam.project_world(T_WORLD_CAM, target.world_points())).max() < PROJECTION_TOL_PX


@pytest.mark.parametrize("rpy", TARGET_RPY)
def test_pose_from_the_rendered_image_matches_ground_truth(rpy: tuple[float, float, float]) -> None:
    target = _target(rpy)
    uv = BlobDetector(colours_from_rgba(target.colours)).points(_render(target))
    assert uv is not None
    K = Intrinsics.from_K(CAM.K)
    T_hat = pose_from_discs(np.array(target.points), K.to_normalized(uv), RADIUS)
    T_true = np.linalg.inv(T_WORLD_CAM) @ target.T_world_target
    assert np.linalg.norm(T_hat[:3, 3] - T_true[:3, 3]) < POSE_TOL_M
    assert rotation_angle(T_hat[:3, :3], T_true[:3, :3]) < POSE_TOL_RAD


def test_a_disc_out_of_view_is_reported_missing_and_the_order_is_by_colour() -> None:
    target = _target((0.0, 0.0, 0.0), position=(2.0 + 0.3, 0.0, 0.0))  # +x of the target: off the image's left
    det = BlobDetector(colours_from_rgba(target.colours))
    blobs = det.detect(_render(target))
    assert det.points(_render(target)) is None
    seen = [b is not None for b in blobs]
    assert seen.count(False) >= 1 and seen.count(True) >= 1


def test_moments_of_drawn_shapes() -> None:
    """Area, centroid and orientation of an ellipse drawn by OpenCV (closed forms: area, centre, angle)."""
    img = np.zeros((240, 320, 3), np.uint8)
    a, b, ang = 40, 15, 30.0
    cv2.ellipse(img, (150, 110), (a, b), ang, 0, 360, (255, 0, 0), -1)
    cv2.circle(img, (60, 60), 12, (0, 255, 0), -1)
    det = BlobDetector(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    red, green = det.detect(img)
    assert red is not None and green is not None
    # a filled OpenCV ellipse includes its one-pixel outline: about pi (a + 1/2) (b + 1/2) pixels; the
    # rasterised outline is ragged by ~1/2 px along a 180 px perimeter, i.e. ~2 % of the area
    assert red.area == pytest.approx(math.pi * (a + 0.5) * (b + 0.5), rel=0.02)
    assert (red.u, red.v) == pytest.approx((150.0, 110.0), abs=0.05)
    # v points down, so OpenCV's clockwise-on-screen angle is the positive image angle
    assert red.moments.orientation == pytest.approx(math.radians(ang), abs=math.radians(1.0))
    assert (green.u, green.v) == pytest.approx((60.0, 60.0), abs=0.05)
    # moments of the full image shifted consistently with the region's
    m = image_moments((img[:, :, 1] > 0).astype(np.uint8))
    assert m.centroid == pytest.approx((60.0, 60.0), abs=0.05)
    assert green.moments.m10 / green.moments.m00 == pytest.approx(green.u)


def test_order_by_angle_is_independent_of_the_input_order_and_bad_images_are_refused() -> None:
    pts = np.array([[10.0, 10.0], [30.0, 12.0], [28.0, 31.0], [9.0, 29.0]])
    ref = order_by_angle(pts)
    for perm in ([3, 2, 1, 0], [1, 3, 0, 2]):
        np.testing.assert_array_equal(order_by_angle(pts[perm]), ref)
    with pytest.raises(ValueError):
        check_rgb8(np.zeros((10, 10, 4), np.uint8))
    with pytest.raises(ValueError):
        check_rgb8(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(ValueError):
        BlobDetector(((1.0, 0.0, 0.0), (1.0, 0.05, 0.0)))  # same hue: labels would swap


def test_same_coloured_spheres_are_found_ordered_and_tracked() -> None:
    """Four red spheres (the scara_ibvs scene): detect_many + order_by_angle, then match_to_previous."""
    from rc2_sim.physics import Obstacle

    centres = [(2.0 + sx * 0.08, sy * 0.08, 0.0) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    obs = [Obstacle(f"s{i}", "sphere", c, radius=0.02) for i, c in enumerate(centres)]
    cam = PinholeCamera(width=320, height=240, fx=300.0, fy=300.0, cx=160.0, cy=120.0)
    with Simulation(load_robot_spec("pendulum").urdf_path, obstacles=obs) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))
        rgb, _ = sim.render(cam, T_WORLD_CAM)
    det = BlobDetector(((0.8, 0.1, 0.1),))
    blobs = det.detect_many(rgb, 4)
    assert len(blobs) == 4
    uv = order_by_angle([[b.u, b.v] for b in blobs])
    expected = order_by_angle(cam.project_world(T_WORLD_CAM, np.array(centres)))
    assert np.abs(uv - expected).max() < PROJECTION_TOL_PX
    # a small motion between frames keeps each point's identity, whatever order the detector gives
    moved = uv + np.array([3.0, -2.0])
    np.testing.assert_array_equal(match_to_previous(uv, moved[[2, 0, 3, 1]]), moved)
    assert len(det.detect_many(rgb, 6)) == 4  # asks for more than there are: the ones found


@pytest.mark.parametrize("kind", ["points", "segment"])
def test_003_p10_4_p10_5_estimation_on_a_rendered_image(kind: str) -> None:
    """The iterative estimator of 003 Problems 10.4/10.5 fed with disc centroids measured on a render.

    The object (P1 red, P2 green, joined by the segment bar) is placed at the manual's relative pose
    x_c,o = [-0.1, 0.1, 0.6, -pi/3] in the camera frame (object z along the optical axis: the
    parallel-plane case of the problems); K_s = 160 I_4, T_s = 1 ms, x_hat(0) = [0, 0, 1, 0].
    """
    from rc2_vision.camera_model import pose4
    from rc2_vision.interaction import segment_features
    from rc2_vision.pose import IterativePoseEstimator, features_of_pose4

    x_co = np.array([-0.1, 0.1, 0.6, -math.pi / 3])
    T_world_obj = T_WORLD_CAM @ pose4(x_co)
    # disc faces toward the camera: the target's +z must point at it, the object frame's z points away,
    # so the target frame is the object frame turned by pi about x (P1 = origin, P2 on +x: unchanged)
    T_world_target = T_world_obj @ np.diag([1.0, -1.0, -1.0, 1.0])
    rpy = (math.atan2(T_world_target[2, 1], T_world_target[2, 2]), -math.asin(T_world_target[2, 0]),
           math.atan2(T_world_target[1, 0], T_world_target[0, 0]))
    target = PlanarTarget(position=tuple(T_world_target[:3, 3]), rpy=rpy, points=((0.0, 0.0), (0.1, 0.0)),
                          disc_radius=0.01, plate_size=(0.0, 0.0), segment=(0, 1))
    np.testing.assert_allclose(target.T_world_target, T_world_target, atol=1e-12)
    uv = BlobDetector(colours_from_rgba(target.colours)).points(_render(target))
    assert uv is not None
    s = Intrinsics.from_K(CAM.K).to_normalized(uv)
    P1P2 = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    # the discs face the camera squarely (no perspective bias): centroids within 0.1 px of the model
    np.testing.assert_allclose(s.reshape(-1), features_of_pose4(x_co, P1P2, "points"), atol=0.1 / CAM.fx)
    s_meas = s.reshape(-1) if kind == "points" else segment_features(s[0], s[1])
    est = IterativePoseEstimator(P1P2, np.array([0.0, 0.0, 1.0, 0.0]), kind=kind, gain=160.0, dt=1e-3)
    hist = est.run(s_meas, 30)
    assert hist[30] < 0.01 * hist[0]
    est.run(s_meas, 170)
    assert np.linalg.norm(est.x_hat[:3] - x_co[:3]) < POSE_TOL_M
    assert abs(est.x_hat[3] - x_co[3]) < POSE_TOL_RAD


def test_target_moves_with_set_pose_and_refuses_bad_parameters() -> None:
    """A moved target renders at its new pose (oracle: the pinhole model at the new pose)."""
    target = _target((0.1, 0.0, 0.2))
    det = BlobDetector(colours_from_rgba(target.colours))
    T_new = pose_matrix((1.95, -0.03, 0.05), (-0.1, 0.15, -0.6))
    with Simulation(load_robot_spec("pendulum").urdf_path, targets=[target]) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))
        sim.target_bodies[0].set_pose(T_new)
        rgb, _ = sim.render(CAM, T_WORLD_CAM)
        world = sim.target_bodies[0].world_points()
    np.testing.assert_allclose(world, target.world_points(T_new))
    uv = det.points(rgb)
    assert uv is not None
    assert np.abs(uv - CAM.project_world(T_WORLD_CAM, world)).max() < PROJECTION_TOL_PX
    for bad in ({"points": ()}, {"disc_radius": 0.0}, {"segment": (0, 0)}, {"segment": (0, 9)},
                {"position": (0.0, math.nan, 0.0)}, {"points": tuple((0.0, float(i)) for i in range(7))}):
        with pytest.raises(ValueError):
            PlanarTarget(**bad)  # type: ignore[arg-type]
