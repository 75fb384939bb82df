"""The ``trajectory_planner`` node with ``timing_law: time_optimal`` in-process: topic waypoints, refusals.

Oracles: the same law computed here with rc2_planning.topp on the same spline path; the model's inverse
dynamics of the published samples against the URDF effort limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_planning.nodes.planner_node import PlannerNode
from rc2_planning.topp import SplinePath, time_optimal
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(200)
use_domain(DOMAIN)

WAIT_S = 20.0  # discovery + one time-optimal plan (~0.3 s of CPU) on a loaded 2-core machine
EXACT = 1e-9  # float64 samples of the same law: round-off only (time_from_start in integer ns: see below)
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S)


class Listener(Node):
    def __init__(self, context: Context) -> None:
        super().__init__("topp_listener", context=context)
        self.trajs: list[JointTrajectory] = []
        self.create_subscription(JointTrajectory, "/joint_trajectory", self.trajs.append, rosutil.LATCHED_QOS)
        self.wp_pub = self.create_publisher(JointTrajectory, "planner/waypoints", 10)


class Harness(PrivateRos):
    def __init__(self, params: dict) -> None:
        super().__init__(DOMAIN, stop_first=True)
        listener = Listener(self.context)
        try:
            self.planner = PlannerNode(context=self.context,
                                       parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        except Exception:
            listener.destroy_node()
            self.close()
            raise
        self.add(self.planner)
        self.listener = self.add(listener)
        self.start()
        assert wait_for(lambda: self.listener.wp_pub.get_subscription_count() >= 1
                        and self.planner.traj_pub.get_subscription_count() >= 1), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[[dict], Harness]]:
    yield from closing_factory(Harness)


def test_topic_waypoints_are_timed_optimally(harness) -> None:  # type: ignore[no-untyped-def]
    h = harness({"timing_law": "time_optimal", "minimize_time": True, "start.position": [0.0, 0.0],
                 "sample_period_s": 0.001, "time_optimal_intervals": 400})
    pts = [[0.9, -0.7], [1.5, 0.6], [0.2, 1.1]]
    msg = JointTrajectory()
    msg.joint_names = JOINTS
    msg.points = [JointTrajectoryPoint(positions=p) for p in pts]
    h.listener.wp_pub.publish(msg)
    assert wait_for(lambda: len(h.listener.trajs) == 1), f"no trajectory: {h.planner.last_reason}"
    out = h.listener.trajs[0]
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in out.points])
    q = np.array([list(p.positions) for p in out.points])
    qd = np.array([list(p.velocities) for p in out.points])
    qdd = np.array([list(p.accelerations) for p in out.points])
    model = RobotModel.from_robot("planar_2r")
    law = time_optimal(model, SplinePath(np.array([[0.0, 0.0], *pts])),
                       velocity_limit=model.velocity_limit, intervals=400)
    assert t[-1] == pytest.approx(law.duration, abs=1e-9)
    # time_from_start is rounded to integer ns: 0.5 ns x the peak speed (< 10 rad/s) on top of round-off
    np.testing.assert_allclose(q, law.evaluate(t)[0], atol=EXACT + 0.5e-9 * 10.0)
    np.testing.assert_allclose(q[-1], pts[-1], atol=EXACT)
    limit = np.asarray(model.effort_limit, dtype=float)
    ratio = max(float(np.max(np.abs(model.inverse_dynamics(q[j], qd[j], qdd[j])) / limit)) for j in range(t.size))
    assert 0.999 <= ratio <= 1.0  # at the limit somewhere, never above it


def test_time_optimal_refuses_viscous_friction_and_a_too_short_duration() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(rosutil.ParameterError, match="viscous friction"):
            PlannerNode(context=context, parameter_overrides=[Parameter("timing_law", value="time_optimal"),
                                                              Parameter("viscous_friction", value=[0.1, 0.1])])
        with pytest.raises(rosutil.ParameterError, match="fastest motion"):
            PlannerNode(context=context, parameter_overrides=[
                Parameter("robot", value="pendulum"), Parameter("timing_law", value="time_optimal"),
                Parameter("start.position", value=[0.0]), Parameter("goal.position", value=[math.pi]),
                Parameter("goal.duration_s", value=0.5)])
    finally:
        rclpy.try_shutdown(context=context)
