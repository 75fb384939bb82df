"""``odometry`` node: wheel encoders in, odometric localisation out (thin wrapper of rc2_control.mobile.Odometry).

Subscribes ``joint_states`` (sensor_msgs/JointState with the two wheel joints by name; positions =
encoder angles [rad]) and publishes ``odom`` (nav_msgs/Odometry, header.frame_id ``odom``,
child_frame_id ``base_link``, header.stamp = the joint state's stamp) for every state: the posture
integrated with ``method`` = euler | runge_kutta | exact (003 eqs. (11.83)-(11.85)), its covariance
propagated from independent wheel errors of variance ``wheel_noise`` per radian turned, and the
twist (v, omega) of the last interval (increments / stamp difference; zero on the first state).

Lockstep: every state is answered by one ``odom`` with its stamp. A state whose stamp equals the
last one is answered again with the same message (never integrated twice); an older stamp, a
missing wheel, NaN/inf or an increment above ``max_increment`` is rejected (throttled error and
/diagnostics), never integrated. The first state sets the encoder reference (pose = ``initial_pose``).

References:
    003 §11.7 (odometric localisation), eqs. (11.83)-(11.85); docs/mobile.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry as OdometryMsg
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rc2_control.mobile import ODOMETRY_METHODS, Odometry
from rc2_control.nodes._mobile_msgs import set_planar_pose, wheel_geometry
from rc2_core import rosutil
from rc2_core.directloop import direct_spin
from rc2_core.params import param


@dataclass(frozen=True)
class OdometryParams:
    """Parameters of the ``odometry`` node."""

    robot: str = param("diffdrive", "robot name in config/robots (wheel radius, axle length, wheel joints)")
    method: str = param("runge_kutta", "integration of the wheel increments", choices=ODOMETRY_METHODS)
    wheel_radius: float = param(0.0, "r [m] (0 = from the robot YAML)", low=0.0, high=10.0)
    axle_length: float = param(0.0, "d, distance between the wheel centres [m] (0 = from the robot YAML)",
                               low=0.0, high=100.0)
    initial_pose: tuple[float, ...] = param((0.0, 0.0, 0.0), "pose at the first state (x [m], y [m], theta [rad])",
                                            low=-1e6, high=1e6)
    wheel_noise: float = param(1e-4, "variance of a wheel increment per radian turned [rad^2/rad]", low=0.0, high=1.0)
    twist_variance: float = param(1e-4, "variance reported for v and omega [(m/s)^2, (rad/s)^2]", low=0.0, high=1e3)
    max_increment: float = param(100.0, "largest accepted wheel increment between two states [rad]", low=1e-6)
    frame_id: str = param("odom", "header.frame_id of odom")
    child_frame_id: str = param("base_link", "child_frame_id of odom")


PARAMETER_GROUPS: dict[str, type[Any]] = {"": OdometryParams}


class OdometryNode(Node):
    """The ``odometry`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("odometry", **kwargs)
        self.p: OdometryParams = rosutil.declare_params(self, OdometryParams)
        try:
            if len(self.p.initial_pose) != 3:
                raise ValueError(f"initial_pose: expected 3 values, got {len(self.p.initial_pose)}")
            r, d, self.right, self.left = wheel_geometry(self.p.robot, self.p.wheel_radius, self.p.axle_length)
            self.odo = Odometry(r, d, self.p.method, self.p.initial_pose, self.p.wheel_noise)
        except (ValueError, KeyError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.diag = rosutil.Diagnostics(self, hardware_id=self.p.robot)
        self.diag.update(method=self.p.method, wheel_radius=r, axle_length=d)
        self.n_rejected = 0
        self.n_repeated = 0
        self.n_published = 0
        self.last_ns: int | None = None
        self.last_wheels: np.ndarray | None = None
        self.last_msg: OdometryMsg | None = None
        # transient-local: a recorder that matched this publisher a little late still gets the first ones
        self.pub = self.create_publisher(OdometryMsg, "odom", rosutil.RECORDED_STREAM_QOS)
        self.create_subscription(JointState, "joint_states", self.on_state, rosutil.STATE_QOS)

    def reject(self, key: str, text: str, t_s: float) -> None:
        self.n_rejected += 1
        rosutil.report_rejection(self.log, self.throttle, self.diag, key, text, self.n_rejected, t_s)

    def on_state(self, msg: JointState) -> None:
        t_s = rosutil.stamp_to_s(msg.header.stamp)
        ns = rosutil.stamp_ns(msg.header.stamp)
        if self.last_ns is not None and ns == self.last_ns and self.last_msg is not None:
            self.n_repeated += 1  # the same state again: the same answer, nothing integrated
            self.pub.publish(self.last_msg)
            return
        if self.last_ns is not None and ns < self.last_ns:
            self.reject("old_stamp", f"joint_states stamp {t_s:.9f} s is older than the last one", t_s)
            return
        names = list(msg.name)
        if self.right not in names or self.left not in names or len(msg.position) != len(names):
            self.reject("wheels", f"joint_states without positions of {self.right} and {self.left}", t_s)
            return
        wheels = np.array([msg.position[names.index(self.right)], msg.position[names.index(self.left)]], float)
        if not np.isfinite(wheels).all():
            self.reject("non_finite", f"non-finite wheel positions {wheels.tolist()}", t_s)
            return
        v = w = 0.0
        if self.last_wheels is not None and self.last_ns is not None:
            inc = wheels - self.last_wheels
            if np.max(np.abs(inc)) > self.p.max_increment:
                self.reject("huge_increment", f"wheel increment {inc.tolist()} rad above max_increment", t_s)
                return
            self.odo.update(float(inc[0]), float(inc[1]))
            dt = (ns - self.last_ns) * 1e-9
            r, d = self.odo.r, self.odo.d
            v, w = r * (inc[0] + inc[1]) / 2.0 / dt, r * (inc[0] - inc[1]) / d / dt
        self.last_ns, self.last_wheels = ns, wheels
        self.last_msg = self.message(msg, float(v), float(w))
        self.pub.publish(self.last_msg)
        self.n_published += 1
        self.diag.update(published=self.n_published, repeated=self.n_repeated,
                         distance_m=f"{self.odo.distance:.6g}")
        self.diag.tick(t_s)

    def message(self, state: JointState, v: float, w: float) -> OdometryMsg:
        out = OdometryMsg()
        out.header.stamp = state.header.stamp
        out.header.frame_id = self.p.frame_id
        out.child_frame_id = self.p.child_frame_id
        x, y, th = self.odo.pose
        set_planar_pose(out.pose.pose, x, y, th)
        P = self.odo.P
        cov = np.zeros((6, 6))
        idx = (0, 1, 5)  # x, y, yaw in the (x, y, z, roll, pitch, yaw) order of the message
        for i in range(3):
            for j in range(3):
                cov[idx[i], idx[j]] = P[i, j]
        out.pose.covariance = [float(c) for c in cov.reshape(-1)]
        out.twist.twist.linear.x = v
        out.twist.twist.angular.z = w
        tc = np.zeros((6, 6))
        tc[0, 0] = tc[5, 5] = self.p.twist_variance
        out.twist.covariance = [float(c) for c in tc.reshape(-1)]
        if not math.isfinite(v + w):
            out.twist.twist.linear.x = out.twist.twist.angular.z = 0.0
        return out


def main(argv: list[str] | None = None) -> int:
    """Run the ``odometry`` node (exit 2 on invalid parameters)."""
    # /joint_states from the node's own wait set, the rest in an executor thread (rc2_core.directloop)
    return rosutil.run_node(lambda: OdometryNode(), argv, spin=direct_spin("joint_states"))


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
