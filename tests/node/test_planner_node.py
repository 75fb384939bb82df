"""The ``trajectory_planner`` node in-process: scripted and topic goals, published messages, refusals.

A private rclpy context with the planner and a listener node in an executor thread; every wait is
bounded. ROS_DOMAIN_ID 35 or 36, one per pytest-xdist worker (planning range 35-39), localhost discovery.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_planning.cartesian import quaternion_from_matrix
from rc2_planning.nodes.planner_node import PlannerNode, main
from rc2_planning.timing import Quintic
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(35, 2, override="RC2_TEST_DOMAIN_PLANNING")  # one per pytest-xdist worker
use_domain(DOMAIN)

WAIT_S = 10.0  # discovery + one plan on a loaded 2-core machine
QUIET_S = 1.0  # how long "nothing was published" is watched after a refused goal (latched: would arrive at once)
EXACT = 1e-9  # float64 samples of the same closed-form law: round-off only
WAYPOINT_TOL = 1e-9  # the spline interpolates its waypoints exactly (linear solve round-off)
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S)  # its honesty is tested in tests/unit/test_support.py


class Listener(Node):
    def __init__(self, context: Context) -> None:
        super().__init__("planner_listener", context=context)
        self.trajs: list[JointTrajectory] = []
        self.carts: list[MultiDOFJointTrajectory] = []
        self.paths: list[Path] = []
        self.create_subscription(JointTrajectory, "/joint_trajectory", self.trajs.append, rosutil.LATCHED_QOS)
        self.create_subscription(MultiDOFJointTrajectory, "/cartesian_trajectory", self.carts.append,
                                 rosutil.LATCHED_QOS)
        self.create_subscription(Path, "planner/path", self.paths.append, rosutil.LATCHED_QOS)
        self.goal_pub = self.create_publisher(JointState, "planner/joint_goal", 10)
        self.wp_pub = self.create_publisher(JointTrajectory, "planner/waypoints", 10)
        self.cart_pub = self.create_publisher(PoseStamped, "planner/cartesian_goal", 10)


class Harness(PrivateRos):
    def __init__(self, params: dict) -> None:
        super().__init__(DOMAIN, stop_first=True)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        listener = Listener(self.context)
        try:
            self.planner = PlannerNode(context=self.context, parameter_overrides=overrides)
        except Exception:
            listener.destroy_node()
            self.close()
            raise
        self.add(self.planner)
        self.listener = self.add(listener)
        self.start()
        assert wait_for(lambda: self.listener.goal_pub.get_subscription_count() >= 1
                        and self.listener.cart_pub.get_subscription_count() >= 1
                        and self.listener.wp_pub.get_subscription_count() >= 1
                        and self.planner.traj_pub.get_subscription_count() >= 1), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[[dict], Harness]]:
    yield from closing_factory(Harness)


def _arrays(msg: JointTrajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    q = np.array([list(p.positions) for p in msg.points])
    qd = np.array([list(p.velocities) for p in msg.points])
    qdd = np.array([list(p.accelerations) for p in msg.points])
    return t, q, qd, qdd


def test_scripted_quintic_goal_is_published_latched(harness) -> None:
    h = harness({"timing_law": "quintic", "start.position": [0.0, 0.5], "goal.position": [1.0, -0.5],
                 "goal.duration_s": 2.0, "sample_period_s": 0.01, "start_time_s": 0.25})
    assert wait_for(lambda: len(h.listener.trajs) == 1), "no trajectory"
    msg = h.listener.trajs[0]
    assert list(msg.joint_names) == JOINTS
    assert rosutil.stamp_to_s(msg.header.stamp) == pytest.approx(0.25, abs=1e-9)
    t, q, qd, qdd = _arrays(msg)
    assert t.size == 201 and t[0] == 0.0 and t[-1] == pytest.approx(2.0, abs=1e-9)
    ref = Quintic([0.0, 0.5], [1.0, -0.5], 2.0)
    rq, rqd, rqdd = ref.evaluate(t)
    np.testing.assert_allclose(q, rq, atol=EXACT)
    np.testing.assert_allclose(qd, rqd, atol=EXACT)
    np.testing.assert_allclose(qdd, rqdd, atol=EXACT)
    assert wait_for(lambda: len(h.listener.paths) == 1)
    model = RobotModel.from_robot("planar_2r")
    last = h.listener.paths[0].poses[-1].pose.position
    np.testing.assert_allclose([last.x, last.y, last.z], model.fk(np.array([1.0, -0.5]))[:3, 3], atol=EXACT)


def test_pendulum_min_time_bang_coast_bang(harness) -> None:
    """Swing-up in the minimum time of 200 N m: closed form as in tests/unit/test_mintime.py."""
    h = harness({"robot": "pendulum", "timing_law": "bang_coast_bang", "accel_fraction": 0.25,
                 "minimize_time": True, "start.position": [0.0], "goal.position": [math.pi],
                 "sample_period_s": 0.001})
    assert wait_for(lambda: len(h.listener.trajs) == 1)
    t, q, qd, _ = _arrays(h.listener.trajs[0])
    inertia = 10.0 * 2.0**2 / 3.0
    t_star = math.sqrt(math.pi * inertia / (0.25 * 0.75 * (200.0 - 98.1 * math.sin(math.pi / 6))))
    assert t[-1] == pytest.approx(t_star, abs=1e-5)  # bisection tolerance 1e-6 s + switch sampling
    assert q[-1, 0] == pytest.approx(math.pi, abs=EXACT) and qd[-1, 0] == pytest.approx(0.0, abs=EXACT)


def test_topic_goals_valid_and_refused(harness) -> None:
    h = harness({"timing_law": "cubic", "start.position": [0.0, 0.0], "goal.duration_s": 1.0})
    lst = h.listener

    def goal(pos, names=JOINTS) -> None:
        msg = JointState()
        msg.name = list(names)
        msg.position = [float(v) for v in pos]
        lst.goal_pub.publish(msg)

    for bad, names, reason in (([0.5, float("nan")], JOINTS, "NaN"), ([0.5], ["joint1"], "misses"),
                               ([0.5, 9.0], JOINTS, "joint limits"), ([0.5, 0.5, 0.5], [], "positions")):
        n_before = h.planner.n_rejected
        goal(bad, names)
        assert wait_for(lambda n=n_before: h.planner.n_rejected == n + 1), f"{bad} not refused"
        assert reason.lower() in h.planner.last_reason.lower(), h.planner.last_reason
    goal([3.0, 3.0])  # cubic, 3 rad in 1 s: peak 4.5 rad/s, within the URDF's 10 rad/s
    assert wait_for(lambda: len(lst.trajs) == 1)  # only the feasible goal was published
    np.testing.assert_allclose(list(lst.trajs[-1].points[-1].positions), [3.0, 3.0], atol=EXACT)
    n_before = h.planner.n_rejected
    goal([-6.0, 3.0])  # from [3, 3]: 9 rad in 1 s with a cubic needs 13.5 rad/s > 10 rad/s
    assert wait_for(lambda: h.planner.n_rejected == n_before + 1)
    assert "velocity limit" in h.planner.last_reason
    goal([3.5, 2.0], names=["joint2", "joint1"])  # names reorder to the robot's joint order
    assert wait_for(lambda: len(lst.trajs) == 2)
    np.testing.assert_allclose(list(lst.trajs[-1].points[-1].positions), [2.0, 3.5], atol=EXACT)
    np.testing.assert_allclose(list(lst.trajs[-1].points[0].positions), [3.0, 3.0], atol=EXACT)  # from last end
    n_pub = len(lst.trajs)
    goal([0.0, 0.0], names=["joint1", "elbow"])
    assert wait_for(lambda: "unknown" in h.planner.last_reason)
    time.sleep(QUIET_S)  # nothing may arrive after a refusal (bounded observation window, not a readiness wait)
    assert len(lst.trajs) == n_pub


def test_waypoints_topic_spline_passes_points(harness) -> None:
    h = harness({"timing_law": "spline", "start.position": [0.0, 0.0], "sample_period_s": 0.005})
    msg = JointTrajectory()
    msg.joint_names = JOINTS
    pts = [[0.5, 0.3], [1.0, -0.2], [0.4, 0.6]]
    times = [1.0, 2.0, 3.5]
    for p, t in zip(pts, times):
        pt = JointTrajectoryPoint(positions=p)
        pt.time_from_start.sec = int(t)
        pt.time_from_start.nanosec = round((t - int(t)) * 1e9)
        msg.points.append(pt)
    h.listener.wp_pub.publish(msg)
    assert wait_for(lambda: len(h.listener.trajs) == 1)
    t, q, qd, _ = _arrays(h.listener.trajs[0])
    for p, tt in zip(pts, times):
        j = int(np.argmin(np.abs(t - tt)))
        assert t[j] == pytest.approx(tt, abs=1e-9)
        np.testing.assert_allclose(q[j], p, atol=WAYPOINT_TOL)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=EXACT)  # rest to rest (virtual-point spline)
    # waypoint with NaN: refused
    msg.points[1].positions = [float("nan"), 0.0]
    h.listener.wp_pub.publish(msg)
    assert wait_for(lambda: h.planner.n_rejected == 1)
    assert "NaN" in h.planner.last_reason


def test_cartesian_goal_line_and_unreachable(harness) -> None:
    h = harness({"timing_law": "quintic", "start.position": [0.3, 0.9], "goal.duration_s": 1.5,
                 "cartesian_output": "both", "sample_period_s": 0.01})
    model = RobotModel.from_robot("planar_2r")
    p0 = model.fk(np.array([0.3, 0.9]))[:3, 3]
    goal = PoseStamped()
    goal.header.frame_id = "world"
    goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = 1.0, 0.0, 0.4
    h.listener.cart_pub.publish(goal)
    assert wait_for(lambda: len(h.listener.carts) == 1 and len(h.listener.trajs) == 1)
    cart = h.listener.carts[0]
    assert list(cart.joint_names) == ["tip"]
    pos = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y, p.transforms[0].translation.z]
                    for p in cart.points])
    np.testing.assert_allclose(pos[0], p0, atol=1e-6)
    np.testing.assert_allclose(pos[-1], [1.0, 0.0, 0.4], atol=1e-6)  # IK tolerance 1e-7 m
    d = pos - p0
    assert np.max(np.linalg.norm(np.cross(d, [1.0, 0.0, 0.4] - p0), axis=1)) < 1e-6  # straight line
    _, q, _, _ = _arrays(h.listener.trajs[0])
    fk_end = model.fk(q[-1])[:3, 3]
    np.testing.assert_allclose(fk_end, [1.0, 0.0, 0.4], atol=1e-6)
    # the published orientation is the one the joint motion produces (a planar arm cannot hold it)
    assert len(q) == len(cart.points)
    for j in (0, len(q) // 2, len(q) - 1):
        r = cart.points[j].transforms[0].rotation
        np.testing.assert_allclose([r.x, r.y, r.z, r.w], quaternion_from_matrix(model.fk(q[j])[:3, :3]), atol=EXACT)
    goal.pose.position.x = 2.5  # beyond the 1.6 m reach
    h.listener.cart_pub.publish(goal)
    assert wait_for(lambda: h.planner.n_rejected == 1)
    assert "unreachable" in h.planner.last_reason


def test_scripted_goal_waits_for_the_first_joint_state(harness) -> None:
    """Without start.position the planner plans from the first /joint_states it receives."""
    h = harness({"timing_law": "raised_cosine", "goal.position": [0.5, 0.5], "goal.duration_s": 1.0})
    pub = h.listener.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
    assert wait_for(lambda: pub.get_subscription_count() >= 1)
    time.sleep(QUIET_S)  # bounded observation window: nothing may be planned before a state arrives
    assert not h.listener.trajs
    state = JointState()
    state.name = ["joint2", "joint1"]
    state.position = [-0.2, 0.1]
    state.velocity = [0.0, 0.0]
    pub.publish(state)
    assert wait_for(lambda: len(h.listener.trajs) == 1)
    np.testing.assert_allclose(list(h.listener.trajs[0].points[0].positions), [0.1, -0.2], atol=EXACT)
    np.testing.assert_allclose(list(h.listener.trajs[0].points[-1].positions), [0.5, 0.5], atol=EXACT)


def test_bad_configuration_refuses_to_start() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(rosutil.ParameterError, match=r"goal.position"):
            PlannerNode(context=context, parameter_overrides=[Parameter("goal.position", value=[1.0]),
                                                              Parameter("start.position", value=[0.0, 0.0])])
        with pytest.raises(rosutil.ParameterError, match="scripted goal refused"):
            PlannerNode(context=context, parameter_overrides=[Parameter("goal.position", value=[0.0, 20.0]),
                                                              Parameter("start.position", value=[0.0, 0.0])])
        with pytest.raises(rosutil.ParameterError, match="timing_law"):
            PlannerNode(context=context, parameter_overrides=[Parameter("timing_law", value="septic")])
    finally:
        rclpy.try_shutdown(context=context)


def test_main_exits_2_on_bad_configuration() -> None:
    assert main(["planner", "--ros-args", "-p", "timing_law:=septic"]) == 2
