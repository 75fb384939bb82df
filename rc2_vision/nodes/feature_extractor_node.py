"""``feature_extractor`` node: coloured-disc features and the object's pose from camera images.

Thin wrapper around :class:`rc2_vision.features.BlobDetector` and
:func:`rc2_vision.pose.pose_from_discs`.

Topics in: ``camera/image_raw`` (sensor_msgs/Image, rgb8 or bgr8), ``camera/camera_info``
(sensor_msgs/CameraInfo: K gives the intrinsics; needed for the pose only).
Topics out, stamped with the image's stamp and frame_id (in lockstep: the state the image was
rendered for):

- ``vision/features`` (geometry_msgs/PolygonStamped): one point per configured colour, in colour
  order, x = u and y = v in pixels, z = 0. When any blob is missing the polygon is EMPTY (a
  consumer must not servo on a partial set) and /diagnostics names the missing colours.
- ``vision/object_pose`` (geometry_msgs/PoseStamped): pose of the target frame in the camera
  optical frame, from ``object_points`` (the discs' centres on the target's plane) by the
  homography + SVD/Procrustes of 003 S10.1, Gauss-Newton refinement and the discs' perspective-bias
  correction (``pose_method: homography``), or by the iterative estimator with the inverse image
  Jacobian of 003 Problems 10.4 / 10.5 (``iterative_points`` / ``iterative_segment``: the 4-DOF pose
  [x, y, z, alpha] from the first two features, ``pose_iterations`` Euler steps of T_s with gain
  K_s per image, warm-started from the previous image's estimate). Not published while features are
  missing. Until the first CameraInfo has arrived the
  latest image waits for it (features and pose of one image always come together).

Bad input (wrong encoding, data size that does not match width x height x 3, a CameraInfo K that
is not a pinhole matrix) is rejected with a throttled log and /diagnostics; the node never crashes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import Point32, PolygonStamped, PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from rc2_core import rosutil
from rc2_core.params import param
from rc2_vision.camera_model import Intrinsics, pose4
from rc2_vision.features import DEFAULT_COLOURS, Blob, BlobDetector, match_to_previous, order_by_angle
from rc2_vision.interaction import segment_features
from rc2_vision.pose import IterativePoseEstimator, pose_from_discs

ENCODINGS = ("rgb8", "bgr8")
POSE_METHODS = ("homography", "iterative_points", "iterative_segment")


@dataclass(frozen=True)
class FeatureExtractorParams:
    """Parameters of the feature_extractor node."""

    colours: tuple[float, ...] = param(tuple(c for rgb in DEFAULT_COLOURS[:4] for c in rgb),
                                       "disc colours, RGB in [0, 1], 3 values per feature, in feature order "
                                       "(default: red, green, blue, yellow as on rc2_sim.targets)",
                                       low=0.0, high=1.0)
    hue_tol: float = param(10.0, "hue tolerance (OpenCV hue units, 0-180)", low=1.0, high=44.0)
    min_saturation: int = param(90, "pixels less saturated than this are background (0-255)", low=0, high=255)
    min_value: int = param(30, "pixels darker than this are background (0-255)", low=0, high=255)
    min_area: int = param(4, "smallest blob [px]; smaller counts as missing", low=1, high=10_000_000)
    object_points: tuple[float, ...] = param((0.05, 0.05, -0.05, 0.05, -0.05, -0.05, 0.05, -0.05),
                                             "disc centres (x, y) in the target frame, 2 values per feature "
                                             "(() = no pose) [m]")
    blobs_per_colour: int = param(1, "1: one blob per colour, in colour order; n > 1: n blobs of the single "
                                  "colour given, first ordered by angle about their centroid (counter-clockwise "
                                  "from +u), then tracked frame to frame", low=1, high=8)
    pose_method: str = param("homography", "homography (analytic, 003 S10.1, n >= 4 coplanar points) or "
                             "iterative_points / iterative_segment (003 P10.4 / P10.5: the 4-DOF pose [x, y, z, "
                             "alpha] of the object, its z along the optical axis, from the first two features)",
                             choices=POSE_METHODS)
    pose_gain: float = param(160.0, "iterative: K_s [1/s]", low=1e-6)
    pose_dt: float = param(1e-3, "iterative: T_s [s] (K_s T_s < 2)", low=1e-9)
    pose_iterations: int = param(30, "iterative: steps per image (warm-started from the previous image)",
                                 low=1, high=100000)
    pose_initial: tuple[float, ...] = param((0.0, 0.0, 1.0, 0.0), "iterative: x_hat(0) = [x, y, z, alpha] for the "
                                            "first image [m, rad]")
    disc_radius: float = param(0.012, "disc radius for the perspective-bias correction (0 = none) [m]",
                               low=0.0, high=10.0)
    image_qos: str = param("simulator", "QoS of the camera subscriptions: simulator (reliable, transient-local: "
                           "every image of rc2's simulator, the first ones too), reliable (volatile) or sensor_data "
                           "(best effort, as most camera drivers publish)", choices=rosutil.IMAGE_QOS_CHOICES)


class FeatureExtractorNode(Node):
    """The feature_extractor node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("feature_extractor", **kwargs)
        self.p: FeatureExtractorParams = rosutil.declare_params(self, FeatureExtractorParams)
        p = self.p
        try:
            if len(p.colours) % 3 or not p.colours:
                raise ValueError(f"colours: need 3 values per feature, got {len(p.colours)}")
            rgb = tuple((p.colours[i], p.colours[i + 1], p.colours[i + 2]) for i in range(0, len(p.colours), 3))
            self.detector = BlobDetector(rgb, p.hue_tol, p.min_saturation, p.min_value, p.min_area)
            self.n = len(rgb) if p.blobs_per_colour == 1 else p.blobs_per_colour
            if p.blobs_per_colour > 1 and len(rgb) != 1:
                raise ValueError("blobs_per_colour > 1 needs exactly one colour")
            self.previous: np.ndarray | None = None
            self.object_xy: np.ndarray | None = None
            if p.object_points:
                if len(p.object_points) != 2 * self.n:
                    raise ValueError(f"object_points: need {2 * self.n} values (x, y per feature), "
                                     f"got {len(p.object_points)}")
                if self.n < 4 and p.pose_method == "homography":
                    raise ValueError("object_points: the homography pose needs at least 4 features")
                self.object_xy = np.asarray(p.object_points, dtype=float).reshape(-1, 2)
            self.estimator: IterativePoseEstimator | None = None
            if p.pose_method != "homography" and self.object_xy is not None:
                if len(p.pose_initial) != 4:
                    raise ValueError(f"pose_initial: need 4 values, got {len(p.pose_initial)}")
                P = np.column_stack([self.object_xy[:2], np.zeros(2)])
                self.estimator = IterativePoseEstimator(P, np.asarray(p.pose_initial, dtype=float),
                                                        kind=p.pose_method.removeprefix("iterative_"),
                                                        gain=p.pose_gain, dt=p.pose_dt)
        except ValueError as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self)
        self.diag.update(features=self.n, images=0, lost=0, rejected=0)
        self.intrinsics: Intrinsics | None = None
        # images that came before the first CameraInfo (the pose needs K), in order; a late match delivers
        # the camera's transient-local history of both topics, in no particular order between them
        self.deferred: list[Image] = []
        self.n_images = 0
        self.n_lost = 0
        self.n_rejected = 0
        # one output per image, from the first: transient-local, so a late recorder or servo still gets them
        self.features_pub = self.create_publisher(PolygonStamped, "vision/features", rosutil.RECORDED_STREAM_QOS)
        self.pose_pub = self.create_publisher(PoseStamped, "vision/object_pose", rosutil.RECORDED_STREAM_QOS)
        qos = rosutil.image_qos(p.image_qos)
        self.create_subscription(Image, "camera/image_raw", self.on_image, qos)
        self.create_subscription(CameraInfo, "camera/camera_info", self.on_info, qos)

    def reject(self, key: str, text: str, t_s: float) -> None:
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def on_info(self, msg: CameraInfo) -> None:
        try:
            self.intrinsics = Intrinsics.from_K(list(msg.k), int(msg.width), int(msg.height))
        except ValueError as exc:
            self.reject("camera_info", f"camera/camera_info: {exc}", rosutil.stamp_to_s(msg.header.stamp))
            return
        deferred, self.deferred = self.deferred, []
        for img in deferred:
            self.on_image(img)

    def decode(self, msg: Image, t: float) -> np.ndarray | None:
        """The image as an (H, W, 3) rgb array, or None (rejected, with the reason)."""
        if msg.encoding not in ENCODINGS:
            self.reject("encoding", f"camera/image_raw: encoding {msg.encoding!r} is not one of {list(ENCODINGS)}", t)
            return None
        h, w, step = int(msg.height), int(msg.width), int(msg.step)
        if h < 1 or w < 1 or step < 3 * w or len(msg.data) != step * h:
            self.reject("image_size", f"camera/image_raw: {len(msg.data)} bytes do not fit {w}x{h} with step {step}",
                        t)
            return None
        buf = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(h, step)[:, :3 * w].reshape(h, w, 3)
        return buf[:, :, ::-1] if msg.encoding == "bgr8" else buf

    def on_image(self, msg: Image) -> None:
        t = rosutil.stamp_to_s(msg.header.stamp)
        if self.object_xy is not None and self.intrinsics is None:
            if len(self.deferred) < rosutil.CAMERA_QOS.depth:  # processed when the first CameraInfo arrives
                self.deferred.append(msg)
            return
        rgb = self.decode(msg, t)
        if rgb is None:
            return
        self.n_images += 1
        out = PolygonStamped()
        out.header = msg.header
        blobs: list[Blob | None]
        if self.p.blobs_per_colour == 1:
            blobs = list(self.detector.detect(np.ascontiguousarray(rgb)))
        else:
            many = self.detector.detect_many(np.ascontiguousarray(rgb), self.n)
            blobs = [*many, *([None] * (self.n - len(many)))]
        missing = [i for i, b in enumerate(blobs) if b is None]
        if missing:
            self.n_lost += 1
            self.previous = None  # re-acquire by angle
            self.features_pub.publish(out)  # empty: the feature set is incomplete
            self.diag.update(lost=self.n_lost, missing=missing)
            self.diag.set("warn", f"features lost: {len(missing)} of {self.n} blobs not found", t)
            return
        uv = np.array([[b.u, b.v] for b in blobs if b is not None])
        if self.p.blobs_per_colour > 1:
            uv = order_by_angle(uv) if self.previous is None else match_to_previous(self.previous, uv)
            self.previous = uv
        out.polygon.points = [Point32(x=float(u), y=float(v), z=0.0) for u, v in uv]
        self.features_pub.publish(out)
        if self.object_xy is not None and self.intrinsics is not None:
            self.publish_pose(msg, uv)
        self.diag.update(images=self.n_images, missing=[])
        self.diag.set("ok", "tracking", t)
        self.diag.tick(t)

    def publish_pose(self, msg: Image, uv: np.ndarray) -> None:
        assert self.object_xy is not None and self.intrinsics is not None
        try:
            xy = self.intrinsics.to_normalized(uv)
            if self.estimator is None:
                T = pose_from_discs(self.object_xy, xy, self.p.disc_radius)
            else:
                s = xy[:2].reshape(-1) if self.estimator.kind == "points" else segment_features(xy[0], xy[1])
                for _ in range(self.p.pose_iterations):
                    self.estimator.step(s)
                T = pose4(self.estimator.x_hat)
        except (ValueError, np.linalg.LinAlgError) as exc:
            self.reject("pose", f"pose estimation failed: {exc}", rosutil.stamp_to_s(msg.header.stamp))
            return
        if not np.all(np.isfinite(T)):
            self.reject("pose", "pose estimation gave a non-finite pose", rosutil.stamp_to_s(msg.header.stamp))
            return
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in T[:3, 3])
        qx, qy, qz, qw = quaternion_xyzw(T[:3, :3])
        pose.pose.orientation.x, pose.pose.orientation.y = qx, qy
        pose.pose.orientation.z, pose.pose.orientation.w = qz, qw
        self.pose_pub.publish(pose)


def quaternion_xyzw(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix (w >= 0)."""
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0, R[1, 0] - R[0, 1])
    return x, y, z, w


PARAMETER_GROUPS: dict[str, type[Any]] = {"": FeatureExtractorParams}


def main(argv: list[str] | None = None) -> int:
    return rosutil.run_node(FeatureExtractorNode, argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
