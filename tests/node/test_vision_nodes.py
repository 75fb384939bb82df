"""The ``feature_extractor`` and ``visual_servo`` nodes in-process, fed synthetic Image/CameraInfo/feature messages.

Oracles: the pure layer on the same input (rc2_vision.features / pose / control), the pinhole model
at the target's known pose, and the stamps the messages carried. Bad input must give zero velocity
and a /diagnostics status naming the reason. ROS domain keys 220-221 (vision range 220-229).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point32, PolygonStamped, PoseStamped, TwistStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo, Image, JointState

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_core.robots import load_robot_spec
from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_sim.physics import Simulation
from rc2_sim.targets import PlanarTarget
from rc2_vision.camera_model import Intrinsics, pose4
from rc2_vision.control import IBVS, PBVS
from rc2_vision.features import BlobDetector, colours_from_rgba
from rc2_vision.interaction import camera_jacobian
from rc2_vision.nodes.feature_extractor_node import FeatureExtractorNode
from rc2_vision.nodes.visual_servo_node import VisualServoNode
from rc2_vision.pose import rotation_angle
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(220, override="RC2_TEST_DOMAIN_VISION")
use_domain(DOMAIN)

WAIT_S = 10.0  # discovery and one message on a loaded 2-core machine
QUIET_S = 0.5  # how long "nothing was published" is watched after a rejected image
wait_for = waiter(WAIT_S)
EXACT = 1e-9  # the node runs the same float64 code as the oracle: round-off only
PROJECTION_TOL_PX = 0.5  # as tests/unit/test_vision_render.py
POSE_TOL_M, POSE_TOL_RAD = 1e-3, math.radians(0.1)

CAM = PinholeCamera(width=640, height=480, fx=600.0, fy=600.0, cx=320.0, cy=240.0)
T_WORLD_CAM = pose_matrix((2.0, 0.0, 0.5), (math.pi, 0.0, 0.0))
HALF, RADIUS = 0.08, 0.015
TARGET = PlanarTarget(position=(2.05, 0.02, 0.0), rpy=(0.3, -0.2, 1.0),
                      points=((HALF, HALF), (-HALF, HALF), (-HALF, -HALF), (HALF, -HALF)), disc_radius=RADIUS,
                      plate_size=(0.2, 0.2))
OBJECT_POINTS = [c for p in TARGET.points for c in p]


def _render(target: PlanarTarget | None) -> np.ndarray:
    with Simulation(load_robot_spec("pendulum").urdf_path, targets=[target] if target else []) as sim:
        sim.reset(np.array([-math.pi / 2]), np.zeros(1))
        rgb, _ = sim.render(CAM, T_WORLD_CAM)
    return rgb


def _image(rgb: np.ndarray, t: float, encoding: str = "rgb8") -> Image:
    img = Image()
    img.header.stamp, img.header.frame_id = rosutil.s_to_stamp(t), "camera_optical"
    img.height, img.width, img.encoding, img.is_bigendian = rgb.shape[0], rgb.shape[1], encoding, 0
    img.step = 3 * rgb.shape[1]
    img.data = rgb.tobytes()
    return img


def _info(t: float = 0.0) -> CameraInfo:
    info = CameraInfo()
    info.header.stamp, info.header.frame_id = rosutil.s_to_stamp(t), "camera_optical"
    info.width, info.height = CAM.width, CAM.height
    info.k = CAM.K.reshape(-1).tolist()
    return info


class Peer(Node):
    """Publishes the inputs of both nodes and records their outputs."""

    def __init__(self, context: Context) -> None:
        super().__init__("vision_peer", context=context)
        self.features: list[PolygonStamped] = []
        self.poses: list[PoseStamped] = []
        self.twists: list[TwistStamped] = []
        self.commands: list[JointState] = []
        self.diags: list[DiagnosticArray] = []
        # the camera stands in for rc2's simulator, whose camera stream is transient-local
        self.image_pub = self.create_publisher(Image, "camera/image_raw", rosutil.CAMERA_QOS)
        self.info_pub = self.create_publisher(CameraInfo, "camera/camera_info", rosutil.CAMERA_QOS)
        self.feat_pub = self.create_publisher(PolygonStamped, "vision/features", 10)
        self.pose_pub = self.create_publisher(PoseStamped, "vision/object_pose", 10)
        self.state_pub = self.create_publisher(JointState, "joint_states", rosutil.STATE_QOS)
        self.create_subscription(PolygonStamped, "vision/features", self.features.append, 10)
        self.create_subscription(PoseStamped, "vision/object_pose", self.poses.append, 10)
        self.create_subscription(TwistStamped, "vision/camera_twist", self.twists.append, 10)
        self.create_subscription(JointState, "joint_commands", self.commands.append, rosutil.STATE_QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diags.append, 10)

    def diag_says(self, node: str, text: str) -> bool:
        return any(s.name == node and text in s.message for d in self.diags for s in d.status)


class Harness(PrivateRos):
    def __init__(self, kind: str, params: dict[str, Any]) -> None:
        super().__init__(DOMAIN, stop_first=True)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        peer = Peer(self.context)
        try:
            cls = FeatureExtractorNode if kind == "extractor" else VisualServoNode
            self.node: Any = cls(context=self.context, parameter_overrides=overrides)
        except Exception:
            peer.destroy_node()
            self.close()
            raise
        self.add(self.node)
        self.peer = self.add(peer)
        self.start()
        pubs = ([self.peer.image_pub, self.peer.info_pub, self.node.features_pub, self.node.pose_pub]
                if kind == "extractor" else [self.peer.feat_pub, self.peer.info_pub, self.peer.pose_pub,
                                             self.node.twist_pub])
        if kind == "servo" and params.get("output") in ("joint_velocity", "joint_torque"):
            pubs += [self.peer.state_pub, self.node.cmd_pub]
        assert wait_for(lambda: all(p.get_subscription_count() >= 1 for p in [*pubs, self.node.diag._pub])), \
            "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[..., Harness]]:
    yield from closing_factory(Harness)


# --- feature_extractor ---------------------------------------------------------------------------------

def test_extractor_publishes_ordered_pixel_features_and_the_pose_with_the_image_stamp(
        harness: Callable[..., Harness]) -> None:
    h = harness("extractor", {"object_points": OBJECT_POINTS, "disc_radius": RADIUS})
    rgb = _render(TARGET)
    h.peer.info_pub.publish(_info())
    assert wait_for(lambda: h.node.intrinsics is not None)
    h.peer.image_pub.publish(_image(rgb, 1.234))
    assert wait_for(lambda: len(h.peer.features) >= 1 and len(h.peer.poses) >= 1)
    f = h.peer.features[0]
    assert (f.header.stamp.sec, f.header.stamp.nanosec) == (1, 234_000_000)
    assert f.header.frame_id == "camera_optical"
    uv = np.array([[p.x, p.y] for p in f.polygon.points])
    oracle = BlobDetector(colours_from_rgba(TARGET.colours)).points(rgb)
    assert oracle is not None
    np.testing.assert_allclose(uv, oracle, atol=1e-4)  # Point32 is float32: 1e-4 px at 640 px
    assert np.abs(uv - CAM.project_world(T_WORLD_CAM, TARGET.world_points())).max() < PROJECTION_TOL_PX
    pm = h.peer.poses[0]
    assert pm.header.stamp == f.header.stamp
    T_true = np.linalg.inv(T_WORLD_CAM) @ TARGET.T_world_target
    p = pm.pose.position
    assert np.linalg.norm([p.x - T_true[0, 3], p.y - T_true[1, 3], p.z - T_true[2, 3]]) < POSE_TOL_M
    o = pm.pose.orientation
    x, y, z, w = o.x, o.y, o.z, o.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    assert rotation_angle(R, T_true[:3, :3]) < POSE_TOL_RAD


def test_extractor_gets_the_images_sent_before_it_matched_and_hears_other_cameras_by_image_qos() -> None:
    """The simulator's camera is transient-local: images sent before the extractor existed still reach it.
    A volatile camera (most drivers) is heard with ``image_qos: reliable``; the default reader cannot match it."""
    rgb = _render(TARGET)
    ros = PrivateRos(DOMAIN, stop_first=True)
    try:
        sim = ros.add(Peer(ros.context))
        sim.info_pub.publish(_info())
        for k in range(3):  # before the extractor exists
            sim.image_pub.publish(_image(rgb, 0.04 * k))
        ros.add(FeatureExtractorNode(context=ros.context, parameter_overrides=[
            Parameter("object_points", value=OBJECT_POINTS)]))
        other = ros.add(Node("volatile_camera", context=ros.context))
        vol_image = other.create_publisher(Image, "camera/image_raw", 10)
        vol_info = other.create_publisher(CameraInfo, "camera/camera_info", 10)
        ros.start()
        assert wait_for(lambda: len(sim.features) == 3), f"{len(sim.features)} of the 3 early images"
        assert [f.header.stamp.nanosec for f in sim.features] == [0, 40_000_000, 80_000_000]
        assert vol_image.get_subscription_count() == 0 and vol_info.get_subscription_count() == 0  # cannot match
    finally:
        ros.close()
    ros = PrivateRos(DOMAIN, stop_first=True)
    try:
        peer = ros.add(Peer(ros.context))
        ros.add(FeatureExtractorNode(context=ros.context, parameter_overrides=[
            Parameter("object_points", value=OBJECT_POINTS), Parameter("image_qos", value="reliable")]))
        cam = ros.add(Node("volatile_camera", context=ros.context))
        vol_image = cam.create_publisher(Image, "camera/image_raw", 10)
        vol_info = cam.create_publisher(CameraInfo, "camera/camera_info", 10)
        ros.start()
        assert wait_for(lambda: vol_image.get_subscription_count() >= 1 and vol_info.get_subscription_count() >= 1)
        vol_info.publish(_info())
        vol_image.publish(_image(rgb, 1.0))
        assert wait_for(lambda: len(peer.features) == 1 and len(peer.poses) == 1)
    finally:
        ros.close()


@pytest.mark.parametrize("method", ["iterative_points", "iterative_segment"])
def test_extractor_iterative_pose_003_p10_4_p10_5(harness: Callable[..., Harness], method: str) -> None:
    """The manual's relative pose x_c,o = [-0.1, 0.1, 0.6, -pi/3] from a rendered P1 P2 (K_s = 160, T_s = 1 ms)."""
    x_co = np.array([-0.1, 0.1, 0.6, -math.pi / 3])
    T_wt = T_WORLD_CAM @ pose4(x_co) @ np.diag([1.0, -1.0, -1.0, 1.0])  # disc faces toward the camera
    rpy = (math.atan2(T_wt[2, 1], T_wt[2, 2]), -math.asin(T_wt[2, 0]), math.atan2(T_wt[1, 0], T_wt[0, 0]))
    target = PlanarTarget(position=tuple(T_wt[:3, 3]), rpy=rpy, points=((0.0, 0.0), (0.1, 0.0)), disc_radius=0.01,
                          plate_size=(0.0, 0.0), segment=(0, 1))
    h = harness("extractor", {"colours": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0], "object_points": [0.0, 0.0, 0.1, 0.0],
                              "pose_method": method, "pose_iterations": 200})
    h.peer.info_pub.publish(_info())
    assert wait_for(lambda: h.node.intrinsics is not None)
    h.peer.image_pub.publish(_image(_render(target), 0.5))
    assert wait_for(lambda: len(h.peer.poses) == 1)
    p, o = h.peer.poses[0].pose.position, h.peer.poses[0].pose.orientation
    assert np.linalg.norm([p.x - x_co[0], p.y - x_co[1], p.z - x_co[2]]) < POSE_TOL_M
    assert abs(2 * math.atan2(o.z, o.w) - x_co[3]) < POSE_TOL_RAD  # a rotation about z only
    assert abs(o.x) < 1e-12 and abs(o.y) < 1e-12


def test_extractor_rejects_bad_images_and_reports_lost_features(harness: Callable[..., Harness]) -> None:
    h = harness("extractor", {})
    rgb = _render(TARGET)
    h.peer.info_pub.publish(_info())  # (without it the pose's images would wait for it)
    assert wait_for(lambda: h.node.intrinsics is not None)
    h.peer.image_pub.publish(_image(rgb, 0.1, encoding="mono8"))
    assert wait_for(lambda: h.peer.diag_says("feature_extractor", "rejected input: encoding"))
    bad = _image(rgb, 0.2)
    bad.height = 100  # data no longer fits
    h.peer.image_pub.publish(bad)
    assert wait_for(lambda: h.peer.diag_says("feature_extractor", "rejected input: image_size"))
    assert not wait_for(lambda: len(h.peer.features) > 0, QUIET_S), "a rejected image gave features"
    h.peer.image_pub.publish(_image(_render(None), 0.3))  # nothing to see
    assert wait_for(lambda: len(h.peer.features) == 1)
    assert len(h.peer.features[0].polygon.points) == 0
    assert wait_for(lambda: h.peer.diag_says("feature_extractor", "features lost: 4 of 4"))
    # bgr8 is accepted (channels swapped back)
    h.peer.image_pub.publish(_image(np.ascontiguousarray(rgb[:, :, ::-1]), 0.4, encoding="bgr8"))
    assert wait_for(lambda: len(h.peer.features) == 2)
    assert len(h.peer.features[1].polygon.points) == 4


# --- visual_servo --------------------------------------------------------------------------------------

S_STAR_PX = np.array([[380.0, 180.0], [260.0, 180.0], [260.0, 300.0], [380.0, 300.0]])
Z_STAR = 0.5


def _features(uv: np.ndarray, t: float) -> PolygonStamped:
    msg = PolygonStamped()
    msg.header.stamp, msg.header.frame_id = rosutil.s_to_stamp(t), "camera_optical"
    msg.polygon.points = [Point32(x=float(u), y=float(v), z=0.0) for u, v in uv]
    return msg


def _ibvs_params(**extra: Any) -> dict[str, Any]:
    return {"desired_features": S_STAR_PX.reshape(-1).tolist(), "desired_depth": [Z_STAR], "gain": 0.8,
            "interaction": "mean", "max_linear": 10.0, "max_angular": 10.0, **extra}


def _twist(m: TwistStamped) -> np.ndarray:
    a, b = m.twist.linear, m.twist.angular
    return np.array([a.x, a.y, a.z, b.x, b.y, b.z])


def test_servo_camera_twist_is_the_ibvs_law_and_holds_on_lost_features(harness: Callable[..., Harness]) -> None:
    h = harness("servo", _ibvs_params())
    uv = S_STAR_PX + np.array([[12.0, -7.0], [9.0, -5.0], [11.0, -2.0], [14.0, -6.0]])
    h.peer.feat_pub.publish(_features(uv, 0.05))  # before CameraInfo: hold
    assert wait_for(lambda: len(h.peer.twists) == 1)
    assert not np.any(_twist(h.peer.twists[0]))
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: no camera/camera_info yet"))
    h.peer.info_pub.publish(_info())
    # the features that came before the CameraInfo are used as soon as it arrives
    assert wait_for(lambda: len(h.peer.twists) == 2)
    assert h.peer.twists[1].header.stamp == rosutil.s_to_stamp(0.05)
    h.peer.feat_pub.publish(_features(uv, 0.1))
    assert wait_for(lambda: len(h.peer.twists) == 3)
    K = Intrinsics.from_K(CAM.K)
    uv32 = uv.astype(np.float32).astype(float)
    expected = IBVS(0.8, "mean").camera_twist(K.to_normalized(uv32), [Z_STAR] * 4, K.to_normalized(S_STAR_PX),
                                              [Z_STAR] * 4)
    np.testing.assert_allclose(_twist(h.peer.twists[1]), expected, atol=EXACT)
    np.testing.assert_allclose(_twist(h.peer.twists[2]), expected, atol=EXACT)
    assert h.peer.twists[2].header.stamp == rosutil.s_to_stamp(0.1)
    h.peer.feat_pub.publish(_features(np.zeros((0, 2)), 0.2))  # lost
    assert wait_for(lambda: len(h.peer.twists) == 4)
    assert not np.any(_twist(h.peer.twists[3]))
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: features lost"))
    h.peer.feat_pub.publish(_features(uv[:3], 0.3))  # size mismatch
    assert wait_for(lambda: len(h.peer.twists) == 5)
    assert not np.any(_twist(h.peer.twists[4]))
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: feature count mismatch"))
    h.peer.feat_pub.publish(_features(S_STAR_PX + 0.01, 0.4))  # at the goal: converged
    assert wait_for(lambda: len(h.peer.twists) == 6)
    assert not np.any(_twist(h.peer.twists[5]))
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: converged"))


def _state(q: np.ndarray, t: float) -> JointState:
    msg = JointState()
    msg.header.stamp = rosutil.s_to_stamp(t)
    msg.name = ["joint1", "joint2", "joint3", "joint4"]
    msg.position = [float(v) for v in q]
    msg.velocity = [0.0] * 4
    return msg


def test_servo_joint_velocity_through_the_scara_jacobian_answers_each_state(
        harness: Callable[..., Harness]) -> None:
    h = harness("servo", _ibvs_params(output="joint_velocity", robot="scara", camera_frame="tool",
                                      feature_timeout_s=0.2))
    q = np.array([0.4, 0.9, 0.1, 0.3])
    h.peer.state_pub.publish(_state(q, 0.001))  # no features yet: zero, still answered
    assert wait_for(lambda: len(h.peer.commands) == 1)
    assert h.peer.commands[0].header.stamp == rosutil.s_to_stamp(0.001)
    assert not np.any(h.peer.commands[0].velocity)
    h.peer.info_pub.publish(_info())
    assert wait_for(lambda: h.node.intrinsics is not None)
    uv = S_STAR_PX + np.array([[5.0, -3.0], [4.0, -2.0], [6.0, -1.0], [5.0, -4.0]])
    h.peer.feat_pub.publish(_features(uv, 0.002))
    assert wait_for(lambda: len(h.peer.twists) == 1)
    h.peer.state_pub.publish(_state(q, 0.003))
    assert wait_for(lambda: len(h.peer.commands) == 2)
    cmd = h.peer.commands[1]
    assert cmd.header.stamp == rosutil.s_to_stamp(0.003)
    model = RobotModel.from_robot("scara")
    K = Intrinsics.from_K(CAM.K)
    Jc = camera_jacobian(model.jacobian(q, "tool"), model.fk(q, "tool"), np.eye(4))
    qd = IBVS(0.8, "mean").joint_velocity(K.to_normalized(uv.astype(np.float32).astype(float)), [Z_STAR] * 4,
                                          K.to_normalized(S_STAR_PX), [Z_STAR] * 4, Jc)
    qd = qd / max(1.0, float(np.max(np.abs(qd) / model.velocity_limit)))
    np.testing.assert_allclose(cmd.velocity, qd, atol=EXACT)
    h.peer.state_pub.publish(_state(q, 0.5))  # features 0.498 s old > 0.2 s timeout
    assert wait_for(lambda: len(h.peer.commands) == 3)
    assert not np.any(h.peer.commands[2].velocity)
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: features older than"))
    bad = _state(q, 0.6)
    bad.position = [float("nan")] * 4
    h.peer.state_pub.publish(bad)
    assert wait_for(lambda: len(h.peer.commands) == 4)
    assert not np.any(h.peer.commands[3].velocity)
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "rejected input: joint_states"))


def test_servo_joint_torque_is_pd_plus_gravity_and_holds_with_gravity(harness: Callable[..., Harness]) -> None:
    h = harness("servo", _ibvs_params(output="joint_torque", pd_kp=300.0, pd_kd=40.0, hold_damping=5.0,
                                      interaction="current"))
    h.peer.info_pub.publish(_info())
    assert wait_for(lambda: h.node.intrinsics is not None)
    uv = S_STAR_PX + np.array([[5.0, -3.0], [4.0, -2.0], [6.0, -1.0], [5.0, -4.0]])
    h.peer.feat_pub.publish(_features(uv, 0.002))
    assert wait_for(lambda: len(h.peer.twists) == 1)
    q, qd = np.array([0.4, 0.9, 0.1, 0.3]), np.array([0.1, -0.2, 0.05, 0.3])
    msg = _state(q, 0.004)
    msg.velocity = qd.tolist()
    h.peer.state_pub.publish(msg)
    assert wait_for(lambda: len(h.peer.commands) == 1)
    model = RobotModel.from_robot("scara")
    K = Intrinsics.from_K(CAM.K)
    s = K.to_normalized(uv.astype(np.float32).astype(float))
    Jc = camera_jacobian(model.jacobian(q, "tool"), model.fk(q, "tool"), np.eye(4))
    from rc2_vision.control import PDGravity
    from rc2_vision.interaction import points_matrix

    J = points_matrix(s, [Z_STAR] * 4) @ Jc
    tau = PDGravity(300.0, 40.0).torque((K.to_normalized(S_STAR_PX) - s).reshape(-1), J, qd, model.gravity(q))
    np.testing.assert_allclose(h.peer.commands[0].effort, np.clip(tau, -model.effort_limit, model.effort_limit),
                               atol=EXACT)
    assert h.peer.commands[0].header.stamp == rosutil.s_to_stamp(0.004)
    h.peer.feat_pub.publish(_features(np.zeros((0, 2)), 0.006))  # lost: hold with gravity and damping
    assert wait_for(lambda: len(h.peer.twists) == 2)
    msg = _state(q, 0.008)
    msg.velocity = qd.tolist()
    h.peer.state_pub.publish(msg)
    assert wait_for(lambda: len(h.peer.commands) == 2)
    np.testing.assert_allclose(h.peer.commands[1].effort, model.gravity(q) - 5.0 * qd, atol=EXACT)


def test_servo_waits_for_the_features_of_an_image_state(harness: Callable[..., Harness]) -> None:
    """image_period_s: the state an image was rendered for is answered once that image's features are in."""
    h = harness("servo", _ibvs_params(output="joint_velocity", image_period_s=0.04, image_wait_s=1.0))
    h.peer.info_pub.publish(_info())
    assert wait_for(lambda: h.node.intrinsics is not None)
    q = np.array([0.4, 0.9, 0.1, 0.3])
    uv = S_STAR_PX + 5.0
    h.peer.state_pub.publish(_state(q, 0.04))
    assert not wait_for(lambda: len(h.peer.commands) > 0, QUIET_S), "answered before its image's features"
    h.peer.feat_pub.publish(_features(uv, 0.04))
    assert wait_for(lambda: len(h.peer.commands) == 1)
    assert h.peer.commands[0].header.stamp == rosutil.s_to_stamp(0.04)
    assert np.any(h.peer.commands[0].velocity)
    h.peer.state_pub.publish(_state(q, 0.06))  # between images: at once, with the latest features
    assert wait_for(lambda: len(h.peer.commands) == 2)
    np.testing.assert_allclose(h.peer.commands[1].velocity, h.peer.commands[0].velocity, atol=EXACT)
    h.peer.state_pub.publish(_state(q, 0.08))  # its image never comes: zero after image_wait_s
    assert wait_for(lambda: len(h.peer.commands) == 3)
    assert not np.any(h.peer.commands[2].velocity)
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "no features for the image of t = 0.080 s"))


def _pose_msg(T: np.ndarray, t: float) -> PoseStamped:
    from rc2_vision.nodes.feature_extractor_node import quaternion_xyzw

    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = rosutil.s_to_stamp(t), "camera_optical"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in T[:3, 3])
    q = quaternion_xyzw(T[:3, :3])
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    return msg


def test_servo_pbvs_twist_from_the_pose_and_rejects_a_bad_pose(harness: Callable[..., Harness]) -> None:
    h = harness("servo", {"law": "pbvs", "gain": 0.7, "desired_pose_xyz": [0.0, 0.0, 0.6],
                          "desired_pose_rpy": [math.pi, 0.0, 0.0], "max_linear": 10.0, "max_angular": 10.0})
    assert wait_for(lambda: h.peer.pose_pub.get_subscription_count() >= 1)
    T = pose_matrix((0.05, -0.03, 0.7), (math.pi - 0.1, 0.05, 0.4))
    h.peer.pose_pub.publish(_pose_msg(T, 0.2))
    assert wait_for(lambda: len(h.peer.twists) == 1)
    expected = PBVS(0.7).camera_twist(T, pose_matrix((0.0, 0.0, 0.6), (math.pi, 0.0, 0.0)))
    np.testing.assert_allclose(_twist(h.peer.twists[0]), expected, atol=1e-7)  # float64 quaternion round trip
    assert h.peer.twists[0].header.stamp == rosutil.s_to_stamp(0.2)
    bad = _pose_msg(T, 0.3)
    bad.pose.position.x = float("nan")
    h.peer.pose_pub.publish(bad)
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "rejected input: pose"))
    assert len(h.peer.twists) == 1  # nothing computed from it
    h.peer.pose_pub.publish(_pose_msg(pose_matrix((0.0, 0.0, 0.6 + 1e-4), (math.pi, 0.0, 0.0)), 0.4))
    assert wait_for(lambda: len(h.peer.twists) == 2)
    assert not np.any(_twist(h.peer.twists[1]))
    assert wait_for(lambda: h.peer.diag_says("visual_servo", "hold: converged"))


def test_servo_refuses_bad_parameters() -> None:
    ros = PrivateRos(DOMAIN)
    try:
        for params in ({"law": "ibvs"},  # no desired features
                       {"desired_features": [1.0, 2.0, 3.0]},  # odd count
                       {"law": "fancy"},
                       {"desired_features": [1.0, 2.0], "output": "joint_velocity", "camera_frame": "nowhere"}):
            with pytest.raises(rosutil.ParameterError):
                VisualServoNode(context=ros.context,
                                parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    finally:
        ros.close()
