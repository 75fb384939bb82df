"""The mobile graph in lockstep through ROS: a host of rc2_sim.mobile -> odometry -> mobile_controller -> cmd_vel.

The test thread plays the simulator's lockstep loop with :class:`rc2_sim.nodes.mobile_host.MobileBaseHost`
(publish state k, wait for the cmd_vel stamped t_k, step), as the sim node will. Oracle: the same
closed loop run in pure code (MobileBase + Odometry + PostureRegulation) must give the same
trajectory, and it must reach the goal within 1 cm and 1 degree (Fig. S11.5 setting: Runge-Kutta
odometry, Ts = 0.01 s). ROS domain from key 211 (mobile keys 210-219).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import LaserScan

from rc2_control import mobile as mb
from rc2_control.nodes.mobile_controller_node import MobileControllerNode
from rc2_control.nodes.odometry_node import OdometryNode
from rc2_core import rosutil
from rc2_sim.mobile import LaserScanner, MobileBase
from rc2_sim.nodes.mobile_host import MobileBaseHost, ScanParams
from rc2_sim.physics import Obstacle
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(211, override="RC2_TEST_DOMAIN_MOBILE_GRAPH")
use_domain(DOMAIN)

WAIT_S = 10.0  # discovery and one lockstep round trip on a loaded 2-core machine
TS = 0.01  # [s]
Q0 = (-1.0, 1.0, 0.0)
# the ROS loop runs the same float64 code as the pure loop; yaw crosses the transport as a
# quaternion (a few ulps), which the stable closed loop does not amplify
SAME_TOL = 1e-9
POS_TOL, ANG_TOL = 0.01, math.radians(1.0)
wait_for = waiter(WAIT_S)


class SimHost(Node):
    def __init__(self, context: Context, **host_kwargs) -> None:
        super().__init__("sim", context=context, **{k: v for k, v in host_kwargs.items() if k == "parameter_overrides"})
        self.host = MobileBaseHost(self, "diffdrive", **{k: v for k, v in host_kwargs.items()
                                                          if k != "parameter_overrides"})


class Graph(PrivateRos):
    def __init__(self, host_overrides: list[Parameter] | None = None, controller: bool = True, **host_kwargs) -> None:
        super().__init__(DOMAIN)
        self.sim = self.add(SimHost(self.context, parameter_overrides=host_overrides or [], **host_kwargs))
        self.host = self.sim.host
        self.odo = self.add(OdometryNode(context=self.context, parameter_overrides=[
            Parameter("method", value="runge_kutta"), Parameter("initial_pose", value=list(Q0))]))
        if controller:
            self.ctl = self.add(MobileControllerNode(context=self.context, parameter_overrides=[
                Parameter("law", value="posture_regulation"), Parameter("goal", value=[0.0, 0.0, 0.0])]))
        self.start()

    def close(self) -> None:
        self.host.close()
        super().close()


@pytest.fixture
def graph() -> Iterator[Callable[..., Graph]]:
    yield from closing_factory(Graph)


def pure_loop(steps: int) -> np.ndarray:
    base = MobileBase.from_robot("diffdrive", Q0)
    odo = mb.Odometry(base.config.wheel_radius, base.config.axle_length, "runge_kutta", Q0)
    law, ref = mb.PostureRegulation(), mb.MobileReference()
    prev, out = base.wheel_position.copy(), [base.q.copy()]
    for _ in range(steps):
        v, w = law.step(0.0, odo.q, ref)
        base.step(v, w, TS)
        d = base.wheel_position - prev
        prev = base.wheel_position.copy()
        odo.update(d[0], d[1])
        out.append(base.q.copy())
    return np.array(out)


def test_lockstep_posture_regulation_through_ros_equals_pure_loop(graph) -> None:
    g = graph(host_overrides=[Parameter("mobile.initial_pose", value=list(Q0))])
    assert wait_for(lambda: g.host.state_pub.get_subscription_count() >= 1)
    assert wait_for(lambda: g.odo.pub.get_subscription_count() >= 1 and g.ctl.pub.get_subscription_count() >= 1)
    steps = 800
    Q = [g.host.base.q.copy()]
    for k in range(steps):
        t_ns = round(k * TS * 1e9)
        g.host.publish_state(t_ns)
        assert g.host.wait_command(t_ns, WAIT_S), f"no cmd_vel for state {k}"
        g.host.step(TS)
        Q.append(g.host.base.q.copy())
    Q = np.array(Q)
    np.testing.assert_allclose(Q, pure_loop(steps), atol=SAME_TOL)
    assert math.hypot(Q[-1, 0], Q[-1, 1]) < POS_TOL and abs(mb.wrap_angle(Q[-1, 2])) < ANG_TOL
    assert g.odo.n_repeated == 0 and g.host.gate.n_rejected == 0


class Prober(Node):
    def __init__(self, context: Context, stamped: bool) -> None:
        super().__init__("prober", context=context)
        self.pub = self.create_publisher(TwistStamped if stamped else Twist, "cmd_vel", rosutil.STATE_QOS)
        self.truth: list[OdometryMsg] = []
        self.scans: list[LaserScan] = []
        self.create_subscription(OdometryMsg, "ground_truth/odom", self.truth.append, rosutil.STATE_QOS)
        self.create_subscription(LaserScan, "scan", self.scans.append, 10)


def test_host_twist_scan_and_rejections(graph) -> None:
    obstacles = (Obstacle("wall", "box", (2.0, 0.0, 0.5), size=(1.0, 4.0, 1.0)),)
    g = graph(host_overrides=[Parameter("mobile.twist_stamped", value=False)], controller=False,
              obstacles=obstacles, scan=ScanParams(enabled=True, every=2, beams=90))
    probe = g.add(Prober(g.context, stamped=False))
    assert wait_for(lambda: g.host.truth_pub.get_subscription_count() >= 1 and probe.pub.get_subscription_count() >= 1
                    and g.host.scan_pub is not None and g.host.scan_pub.get_subscription_count() >= 1)
    tw = Twist()
    for k in range(10):
        g.host.publish_state(round(k * 0.1 * 1e9))
        tw.linear.x, tw.angular.z = 0.5, 0.0
        probe.pub.publish(tw)
        assert g.host.wait_command(round(k * 0.1 * 1e9), WAIT_S)
        if k == 0:
            for bad in ((math.nan, 0.0), (0.0, 1e9)):
                tw.linear.x, tw.angular.z = bad
                probe.pub.publish(tw)
            assert wait_for(lambda: g.host.gate.n_rejected == 2)
        g.host.step(0.1)
    g.host.publish_state(1_000_000_000)
    # 1 s at 0.5 m/s straight ahead (the bad twists never applied)
    assert wait_for(lambda: len(probe.truth) == 11)
    last = probe.truth[-1]
    assert last.pose.pose.position.x == pytest.approx(0.5, abs=1e-12)
    assert (last.header.frame_id, last.child_frame_id) == ("odom", "base_link")
    assert rosutil.stamp_ns(last.header.stamp) == 1_000_000_000
    # scans every 2 states, equal to the pure scanner from the same posture: the wall face x = 1.5 ahead
    assert wait_for(lambda: len(probe.scans) == 6)
    ref = LaserScanner(obstacles, 90)
    try:
        # LaserScan.ranges is float32: equal to the float64 ranges to float32 rounding (6e-8 relative)
        np.testing.assert_allclose(np.array(probe.scans[-1].ranges, dtype=float), ref.scan(g.host.base.q), rtol=1.2e-7)
    finally:
        ref.close()
    assert probe.scans[-1].ranges[45] == pytest.approx(1.0, abs=1e-6)  # beam 0 rad: from x = 0.5 to 1.5
    # timeout: no cmd_vel for more than 0.5 s of sim time -> stop
    for _ in range(6):
        g.host.step(0.1)
    assert g.host.gate.n_timeouts == 1 and g.host.base.v == 0.0
