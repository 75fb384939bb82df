"""The sim node's visual targets (``target.<name>.*``): rendered where the parameters put them, moving, on a link.

Oracles: the pinhole projection (rc2_sim.camera.PinholeCamera) of the discs at the pose the parameters
give for each image's stamp (p0 + v t, a sinusoid, or the forward kinematics of the recorded state times
the link offset), the blob detector on the real rendered image, and the node's ground_truth/object_pose.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image, JointState

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_sim.camera import PinholeCamera, pose_matrix
from rc2_sim.nodes.sim_node import SimNode, spin, validate_parameters
from rc2_sim.targets import DISC_COLOURS
from rc2_vision.features import BlobDetector, colours_from_rgba
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(1110)
use_domain(DOMAIN)

WAIT_S = 30.0  # discovery + a few hundred lockstep steps with rendering on a loaded 2-core machine
wait_for = waiter(WAIT_S, period=0.002)
# Discs facing the camera: the centroid is the projected centre to 0.02-0.06 px (tests/unit/test_vision_render.py);
# the bound for the rendered image.
PROJECTION_TOL_PX = 0.5
# ground_truth/object_pose against the pose computed here: pybullet's link poses are single precision
# (~1e-8 m at 1 m); a world target's pose is exact to round-off.
POSE_TOL = 1e-6
CAM = PinholeCamera(320, 240, 300.0, 300.0, 160.0, 120.0)
JOINTS = ["joint1", "joint2", "joint3", "joint4"]
Q0 = [-0.20406335748244275, 1.5006889106666443, 0.1, -0.9966255531842017]  # scara: tool at (1.25, 0.76, 0.6)
SQUARE = [0.06, 0.06, -0.06, 0.06, -0.06, -0.06, 0.06, -0.06]


class Driver(Node):
    """Answers each scara state with constant joint velocities; keeps states, images and true poses."""

    def __init__(self, context: Context, qd: list[float]) -> None:
        super().__init__("driver", context=context)
        self.qd = qd
        self.states: dict[int, JointState] = {}
        self.images: list[Image] = []
        self.truth: list[PoseStamped] = []
        self.pub = self.create_publisher(JointState, "/joint_commands", rosutil.STATE_QOS)
        self.create_subscription(JointState, "/joint_states", self.on_state, rosutil.STATE_QOS)
        self.create_subscription(Image, "camera/image_raw", self.images.append, 50)
        self.create_subscription(PoseStamped, "ground_truth/object_pose", self.truth.append, 50)

    def on_state(self, msg: JointState) -> None:
        self.states[rosutil.stamp_ns(msg.header.stamp)] = msg
        out = JointState()
        out.header.stamp, out.name, out.velocity = msg.header.stamp, list(JOINTS), list(self.qd)
        self.pub.publish(out)


class Harness(PrivateRos):
    def __init__(self, params: dict[str, Any], qd: list[float]) -> None:
        super().__init__(DOMAIN)
        base = {"robot": "scara", "rate_hz": 500.0, "command_mode": "velocity", "initial_position": Q0,
                "camera.enabled": True, "camera.rate_hz": 50.0}
        self.sim = SimNode(context=self.context,
                           parameter_overrides=[Parameter(k, value=v) for k, v in (base | params).items()])
        self.driver = self.add(Driver(self.context, qd))
        self.start()
        self.sim_thread = threading.Thread(target=spin, args=(self.sim,), daemon=True)
        self.sim_thread.start()

    def close(self) -> None:
        self.sim._stop.set()
        self.sim_thread.join(5.0)
        assert not self.sim_thread.is_alive(), "sim loop did not stop"
        self.stop_executor()
        self.sim.close()
        self.sim.destroy_node()
        self.destroy()


@pytest.fixture
def harness() -> Iterator[Callable[..., Harness]]:
    yield from closing_factory(Harness)


def _rgb(img: Image) -> np.ndarray:
    return np.frombuffer(bytes(img.data), dtype=np.uint8).reshape(img.height, img.width, 3)


def _pose(m: PoseStamped) -> np.ndarray:
    p, o = m.pose.position, m.pose.orientation
    x, y, z, w = o.x, o.y, o.z, o.w
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = [p.x, p.y, p.z]
    return T


def _points(T_world_target: np.ndarray) -> np.ndarray:
    xy = np.array(SQUARE).reshape(-1, 2)
    P = np.column_stack([xy, np.zeros(len(xy))])
    out: np.ndarray = P @ T_world_target[:3, :3].T + T_world_target[:3, 3]
    return out


def _check_images(h: Harness, T_world_cam: np.ndarray, T_world_target: Callable[[float, JointState], np.ndarray],
                  n: int = 6) -> None:
    assert wait_for(lambda: len(h.driver.images) >= n and len(h.driver.truth) >= n)
    detector = BlobDetector(colours_from_rgba(DISC_COLOURS[:4]))
    truth = {rosutil.stamp_ns(m.header.stamp): _pose(m) for m in h.driver.truth}
    for img in h.driver.images[:n]:
        ns = rosutil.stamp_ns(img.header.stamp)
        T = T_world_target(ns * 1e-9, h.driver.states[ns])
        uv = detector.points(_rgb(img))
        assert uv is not None, f"a disc is missing at t = {ns * 1e-9}"
        assert np.abs(uv - CAM.project_world(T_world_cam, _points(T))).max() < PROJECTION_TOL_PX
        np.testing.assert_allclose(truth[ns], np.linalg.inv(T_world_cam) @ T, atol=POSE_TOL)


def test_a_moving_target_is_rendered_where_its_motion_puts_it(harness) -> None:
    """World target: p(t) = p0 + v t + a sin(2 pi f t), R(t) = exp([omega] t) R0; camera 0.6 m above, looking down."""
    p0, v, a, f, w = np.array([1.2, 0.8, 0.0]), np.array([0.1, -0.05, 0.0]), np.array([0.0, 0.02, 0.0]), 2.0, 0.5
    T_wc = pose_matrix((1.2, 0.8, 0.6), (math.pi, 0.0, 0.0))
    h = harness({"targets": ["plate"], "target.plate.position": p0.tolist(), "target.plate.points": SQUARE,
                 "target.plate.velocity": v.tolist(), "target.plate.amplitude": a.tolist(),
                 "target.plate.frequency_hz": f, "target.plate.angular_velocity": [0.0, 0.0, w],
                 "camera.xyz": [1.2, 0.8, 0.6], "camera.rpy": [math.pi, 0.0, 0.0]}, [0.0] * 4)

    def T_world_target(t: float, _state: JointState) -> np.ndarray:
        return pose_matrix(p0 + v * t + a * math.sin(2 * math.pi * f * t), (0.0, 0.0, w * t))

    _check_images(h, T_wc, T_world_target)
    # it did move: 6 images at 50 Hz = 0.1 s, 1 cm along x
    assert rosutil.stamp_ns(h.driver.images[5].header.stamp) == 100_000_000


def test_a_target_on_a_link_follows_the_link(harness) -> None:
    """Eye-to-hand: a fixed camera below scara's tool looking up at a plate carried 5 mm below the tool."""
    model = RobotModel.from_robot("scara")
    T_tool_target = pose_matrix((0.0, 0.0, 0.005), (0.0, 0.0, 0.0))
    T_wc = pose_matrix((1.2, 0.8, 0.0), (0.0, 0.0, 0.0))
    h = harness({"targets": ["plate"], "target.plate.link": "tool", "target.plate.position": [0.0, 0.0, 0.005],
                 "target.plate.points": SQUARE, "camera.xyz": [1.2, 0.8, 0.0], "camera.rpy": [0.0, 0.0, 0.0]},
                [0.1, -0.1, 0.05, 1.0])

    def T_world_target(_t: float, state: JointState) -> np.ndarray:
        out: np.ndarray = model.fk(np.array(state.position), "tool") @ T_tool_target
        return out

    _check_images(h, T_wc, T_world_target)


def test_bad_target_parameters_refuse_to_start() -> None:
    context = Context()
    rclpy.init(context=context)
    base = {"robot": "scara", "targets": ["t"]}
    try:
        for params, text in (({"target.t.points": [0.1, 0.2, 0.3]}, "target.t: points needs"),
                             ({"target.t.points": [0.0] * 14}, "1 to 6 discs"),
                             ({"target.t.segment": [0, 4]}, r"segment \[0, 4\] must name two different"),
                             ({"target.t.segment": [1, 1]}, r"segment \[1, 1\] must name two different"),
                             ({"target.t.position": [0.0, 1.0]}, "target.t: position needs 3"),
                             ({"target.t.plate_size": [0.1]}, "plate_size"),
                             ({"target.t.disc_radius": 0.0}, "disc_radius"),
                             ({"target.t.frequency_hz": -1.0}, "frequency_hz"),
                             ({"target.t.link": "nowhere"}, "target.t.link: unknown link 'nowhere'"),
                             ({"target.t.link": "tool", "target.t.velocity": [0.1, 0.0, 0.0]},
                              "moves with the link")):
            with pytest.raises(ValueError, match=text):
                SimNode(context=context,
                        parameter_overrides=[Parameter(k, value=v) for k, v in (base | params).items()])
    finally:
        rclpy.try_shutdown(context=context)


def test_the_launcher_check_names_a_target_list_of_the_wrong_length() -> None:
    """``validate_parameters`` (run by rc2 launch before anything starts) on the flat scenario parameters."""
    for params, text in (({"targets": ["p"], "target.p.position": [1.0, 2.0]}, "'target.p.position' needs 3"),
                         ({"targets": ["p"], "target.p.plate_size": [0.1, 0.1, 0.1]}, "'target.p.plate_size' needs 2"),
                         ({"targets": ["p"], "target.p.points": [0.1, 0.2, 0.3]}, "'target.p.points' needs")):
        with pytest.raises(ValueError, match=text):
            validate_parameters(params, JOINTS)
    validate_parameters({"targets": ["p"], "target.p.position": [1.0, 2.0, 3.0], "target.p.points": SQUARE}, JOINTS)
