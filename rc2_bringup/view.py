"""``rc2 view``: a live view of a running graph in the browser, through Rerun (rerun-sdk).

    rc2 view [--robot NAME] [--namespace NS] [--web-port 9090] [--grpc-port 9876] [--rate HZ]

A hidden node (or the ``viewer`` node that a scenario's ``view: true`` or ``rc2 launch --view``
adds, then a joint-state subscriber the simulator waits for) subscribes to ``joint_states``,
``controller/reference`` and ``camera/image_raw`` of a namespace and logs, on the ``sim_time``
timeline (header stamps):

- ``world/robot``: the robot as a stick figure, one segment per URDF joint from the parent link's
  origin to the child link's, every link's pose by forward kinematics
  (:meth:`rc2_control.model.RobotModel.fk`, the frames ``rc2 bag add-tf`` writes);
- ``world/frames/LINK``: each link's axes (x red, y green, z blue, 0.1 m);
- ``camera``: the simulator's camera image;
- ``joints/q/JOINT`` and ``joints/q_ref/JOINT``: joint positions and references [rad] as plots.

It serves Rerun's web viewer from the wheel (no network needed) at ``http://localhost:WEB_PORT``
and the data over gRPC at ``GRPC_PORT``; a browser that connects late gets everything logged so
far. States are logged at most ``--rate`` times per second of sim time (a 1 kHz simulator would
otherwise flood the viewer); the viewer never takes part in lockstep, so it cannot slow a run.

The scene (link poses, segments) is plain NumPy (:class:`RobotScene`); only :func:`main` imports
rclpy and only :class:`RerunView` imports rerun.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rc2_core.params import param

ROBOT_COLOUR = (255, 120, 0)  # the stick figure (the browser test looks for it)
JOINT_COLOUR = (90, 90, 90)
LINK_RADIUS_M = 0.03
AXIS_LENGTH_M = 0.1
DEFAULT_RATE_HZ = 30.0
APP_ID = "rc2_view"


class RobotScene:
    """Link poses and stick-figure segments of a robot at a configuration, by forward kinematics."""

    def __init__(self, robot: str) -> None:
        from rc2_control.model import RobotModel

        self.model = RobotModel.from_robot(robot)
        root = ET.fromstring(Path(self.model.urdf_path).read_text())
        self.links = [e.attrib["name"] for e in root.findall("link") if e.attrib["name"] in self.model.frame_names]
        self.edges: list[tuple[str, str]] = []
        for j in root.findall("joint"):
            parent, child = j.find("parent"), j.find("child")
            if parent is not None and child is not None and {parent.attrib["link"], child.attrib["link"]} <= set(
                    self.links):
                self.edges.append((parent.attrib["link"], child.attrib["link"]))

    def poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """T_world_link (4x4) of every link at ``q`` (model joint order)."""
        return {name: np.asarray(self.model.fk(q, name)) for name in self.links}

    def segments(self, poses: dict[str, np.ndarray]) -> np.ndarray:
        """(E, 2, 3) segment end points: parent link origin -> child link origin, one per URDF joint."""
        return np.array([[poses[p][:3, 3], poses[c][:3, 3]] for p, c in self.edges]).reshape(-1, 2, 3)

    def order(self, names: list[str]) -> list[int] | None:
        """Indices of the model's joints in a JointState's ``names`` (None when some are missing)."""
        if not set(self.model.joint_names) <= set(names):
            return None
        return [names.index(j) for j in self.model.joint_names]


def image_rgb(msg: Any) -> np.ndarray | None:
    """(H, W, 3) uint8 of an rclpy sensor_msgs/Image, or None for an encoding the view does not show."""
    from rc2_bringup.bag_video import image_to_rgb
    from rc2_bringup.bagio import BagError

    try:
        return image_to_rgb(msg)
    except BagError:
        return None


class RerunView:
    """Logs scenes, images and joint values to a Rerun recording served to the web viewer."""

    def __init__(self, scene: RobotScene, web_port: int, grpc_port: int, open_browser: bool = False) -> None:
        import rerun as rr
        import rerun.blueprint as rrb

        self.rr = rr
        self.scene = scene
        rr.init(APP_ID)
        blueprint = rrb.Blueprint(
            rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="robot"),
                           rrb.Vertical(rrb.Spatial2DView(origin="/camera", name="camera"),
                                        rrb.TimeSeriesView(origin="/joints", name="joints")),
                           column_shares=[3, 2]),
            collapse_panels=True)
        self.grpc_uri = rr.serve_grpc(grpc_port=grpc_port, default_blueprint=blueprint)
        rr.serve_web_viewer(web_port=web_port, open_browser=open_browser, connect_to=self.grpc_uri)
        self.url = f"http://localhost:{web_port}/?url={self.grpc_uri.replace('+', '%2B')}"
        rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.states = 0

    def log_state(self, t: float, names: list[str], position: np.ndarray) -> bool:
        """One joint state: robot, frames and joint plots at sim time ``t``; False when it does not fit."""
        rr = self.rr
        idx = self.scene.order(names)
        if idx is None or len(position) < len(names):
            return False
        q = np.asarray(position, dtype=float)[idx]
        poses = self.scene.poses(q)
        rr.set_time("sim_time", duration=t)
        rr.log("world/robot", rr.LineStrips3D(list(self.scene.segments(poses)), colors=[ROBOT_COLOUR],
                                              radii=LINK_RADIUS_M))
        rr.log("world/joints", rr.Points3D([T[:3, 3] for T in poses.values()], colors=[JOINT_COLOUR],
                                           radii=1.4 * LINK_RADIUS_M, labels=list(poses)))
        for name, T in poses.items():
            rr.log(f"world/frames/{name}", rr.Arrows3D(origins=[T[:3, 3]] * 3, vectors=AXIS_LENGTH_M * T[:3, :3].T,
                                                       colors=[(230, 30, 30), (30, 200, 30), (30, 30, 230)]))
        for j, name in enumerate(self.scene.model.joint_names):
            rr.log(f"joints/q/{name}", rr.Scalars(float(q[j])))
        self.states += 1
        return True

    def log_reference(self, t: float, names: list[str], position: np.ndarray) -> None:
        idx = self.scene.order(names)
        if idx is None or len(position) < len(names):
            return
        self.rr.set_time("sim_time", duration=t)
        for j, name in enumerate(self.scene.model.joint_names):
            self.rr.log(f"joints/q_ref/{name}", self.rr.Scalars(float(np.asarray(position)[idx][j])))

    def log_image(self, t: float, rgb: np.ndarray) -> None:
        self.rr.set_time("sim_time", duration=t)
        self.rr.log("camera", self.rr.Image(rgb))


def _stamp_s(msg: Any) -> float:
    return float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)


@dataclass(frozen=True)
class ViewerParams:
    """Parameters of the ``viewer`` node (a scenario's ``view: true``, or ``module: viewer``)."""

    robot: str = param("planar_2r", "robot name (config/robots) or URDF path")
    web_port: int = param(9090, "port of the web viewer", low=1, high=65535)
    grpc_port: int = param(9876, "port of the data stream", low=1, high=65535)
    rate_hz: float = param(DEFAULT_RATE_HZ, "log at most this many states per second of sim time (0: all)",
                           low=0.0)


def attach(node: Any, scene: RobotScene, view: RerunView, rate_hz: float) -> None:
    """Subscribe ``node`` to joint_states, controller/reference and camera/image_raw and log them to ``view``."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image, JointState

    period = 1.0 / rate_hz if rate_hz > 0 else 0.0
    last = {"state": -np.inf, "ref": -np.inf}
    log = node.get_logger()

    def on_state(msg: JointState) -> None:
        try:
            t = _stamp_s(msg)
            if t - last["state"] < period and t >= last["state"]:
                return
            if view.log_state(t, list(msg.name), np.asarray(msg.position, dtype=float)):
                last["state"] = t
                if view.states in (1, 10, 100) or view.states % 1000 == 0:
                    sys.stdout.write(f"[view] {view.states} states logged (t = {t:.3f} s)\n")
                    sys.stdout.flush()
        except Exception as exc:  # a malformed message never takes the viewer down
            log.warning(f"joint_states: {exc}", throttle_duration_sec=5.0)

    def on_ref(msg: JointState) -> None:
        try:
            t = _stamp_s(msg)
            if t - last["ref"] < period and t >= last["ref"]:
                return
            last["ref"] = t
            view.log_reference(t, list(msg.name) or list(scene.model.joint_names), np.asarray(msg.position))
        except Exception as exc:
            log.warning(f"controller/reference: {exc}", throttle_duration_sec=5.0)

    def on_image(msg: Image) -> None:
        try:
            rgb = image_rgb(msg)
            if rgb is not None:
                view.log_image(_stamp_s(msg), rgb)
        except Exception as exc:
            log.warning(f"camera/image_raw: {exc}", throttle_duration_sec=5.0)

    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)  # matches any offer
    node.create_subscription(JointState, "joint_states", on_state, best_effort)
    node.create_subscription(JointState, "controller/reference", on_ref, best_effort)
    node.create_subscription(Image, "camera/image_raw", on_image,
                             QoSProfile(depth=2, reliability=ReliabilityPolicy.BEST_EFFORT))


def _serve(robot: str, web_port: int, grpc_port: int, open_browser: bool) -> tuple[RobotScene, RerunView]:
    """The scene and the served viewer; ValueError with a clear message when either cannot be made."""
    from rc2_core.robots import RobotConfigError

    try:
        scene = RobotScene(robot)
    except (RobotConfigError, OSError, ValueError) as exc:
        raise ValueError(f"robot {robot!r}: {exc}") from None
    try:
        return scene, RerunView(scene, web_port, grpc_port, open_browser=open_browser)
    except ImportError:
        raise ValueError("rerun-sdk is not installed (pip install -c constraints.txt '.[view]')") from None
    except Exception as exc:  # a port in use: rerun raises its own errors
        raise ValueError(f"cannot serve the viewer: {exc}") from None


def _ready(robot: str, namespace: str, url: str, t0: float) -> None:
    sys.stdout.write(f"[view] robot {robot}, namespace '{namespace}': open {url} "
                     f"(ready in {time.monotonic() - t0:.1f} s)\n")
    sys.stdout.flush()


def node_main(argv: list[str]) -> int:
    """The ``viewer`` node of a scenario: ``python -m rc2_bringup.view --ros-args ...`` (ROS parameters)."""
    from rclpy.node import Node

    from rc2_core import rosutil

    t0 = time.monotonic()

    class ViewerNode(Node):
        def __init__(self) -> None:
            super().__init__("viewer")
            p: ViewerParams = rosutil.declare_params(self, ViewerParams)
            scene, view = _serve(p.robot, p.web_port, p.grpc_port, False)
            attach(self, scene, view, p.rate_hz)
            _ready(p.robot, self.get_namespace(), view.url, t0)

    return rosutil.run_node(ViewerNode, ["rc2_view", *argv])


def run_view(ns: argparse.Namespace) -> int:
    """``rc2 view``: subscribe, log, print the URL, spin until SIGINT/SIGTERM."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node

    t0 = time.monotonic()
    try:
        scene, view = _serve(ns.robot, ns.web_port, ns.grpc_port, ns.open)
    except ValueError as exc:
        sys.stderr.write(f"rc2 view: error: {exc}\n")
        return 2
    prefix = "/" + ns.namespace.strip("/") if ns.namespace.strip("/") else "/"
    rclpy.init(args=[])
    node = Node(f"_rc2_view_{os.getpid()}", namespace=prefix, start_parameter_services=False)
    attach(node, scene, view, ns.rate)
    _ready(ns.robot, prefix, view.url, t0)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rc2 view", description=(__doc__ or "").split("\n\n")[1])
    p.add_argument("--robot", default="planar_2r", help="robot name (config/robots) or URDF path")
    p.add_argument("--namespace", default="", help="namespace of the robot's topics")
    p.add_argument("--web-port", type=int, default=9090, help="port of the web viewer")
    p.add_argument("--grpc-port", type=int, default=9876, help="port of the data stream")
    p.add_argument("--rate", type=float, default=DEFAULT_RATE_HZ,
                   help="log at most this many states per second of sim time (0: every one)")
    p.add_argument("--open", action="store_true", help="open the viewer in the default browser")
    return p


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in args:  # started by rc2 launch as the scenario's viewer node
        return node_main(args)
    return run_view(build_parser().parse_args(args))


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
