"""The mobile-robot nodes in-process (odometry, mobile_controller, mobile_planner) fed by synthetic messages.

Wheel encoder states come from the pure kinematic simulator (rc2_sim.mobile), so the odometry
node's output must equal the pure Odometry sample by sample and, with the exact method, the
simulator's ground truth; the controller's cmd_vel must equal the pure law on the same postures;
the planner's plan must equal the pure timed path. Private rclpy context, every wait bounded, ROS
domain from key 210 (mobile keys 210-219), localhost discovery.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg
from nav_msgs.msg import Path
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from rc2_control import mobile as mb
from rc2_control.nodes._mobile_msgs import planar_pose, set_planar_pose
from rc2_control.nodes.mobile_controller_node import MobileControllerNode
from rc2_control.nodes.odometry_node import OdometryNode
from rc2_core import rosutil
from rc2_core.rosutil import ParameterError
from rc2_planning import mobile as pm
from rc2_planning.nodes.mobile_planner_node import MobilePlannerNode
from rc2_sim.mobile import MobileBase
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(210, override="RC2_TEST_DOMAIN_MOBILE")
use_domain(DOMAIN)

WAIT_S = 10.0  # discovery and a few hundred messages on a loaded 2-core machine
TS = 0.01  # [s] state period
# node and pure code run the same float64 operations; only float64 values cross the transport, but
# poses travel as quaternions (yaw -> (z, w) -> atan2): a few ulps of an angle
SAME_TOL = 1e-12
EXACT_TOL = 1e-9  # [m] exact odometry vs the simulator's ground truth (003 Problem 11.17)
wait_for = waiter(WAIT_S)
R_WHEEL, AXLE = 0.05, 0.3  # config/robots/diffdrive.yaml


class Feeder(Node):
    """Publishes joint states, odom, goals; collects odom, cmd_vel and plan."""

    def __init__(self, context: Context) -> None:
        super().__init__("feeder", context=context)
        self.js_pub = self.create_publisher(JointState, "joint_states", rosutil.STATE_QOS)
        self.odom_pub = self.create_publisher(OdometryMsg, "odom", rosutil.STATE_QOS)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.pgoal_pub = self.create_publisher(PoseStamped, "planner/goal", 10)
        self.plan_pub = self.create_publisher(Path, "plan", rosutil.LATCHED_QOS)
        self.odom: list[OdometryMsg] = []
        self.cmd: list[TwistStamped] = []
        self.plans: list[Path] = []
        self.create_subscription(OdometryMsg, "odom", self.odom.append, rosutil.STATE_QOS)
        self.create_subscription(TwistStamped, "cmd_vel", self.cmd.append, rosutil.STATE_QOS)
        self.create_subscription(Path, "plan", self.plans.append, rosutil.LATCHED_QOS)

    def wheels(self, t: float, right: float, left: float, names=("right_wheel_joint", "left_wheel_joint")) -> None:
        msg = JointState()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.name = list(names)
        msg.position = [float(right), float(left)]
        msg.velocity = [0.0, 0.0]
        self.js_pub.publish(msg)

    def pose(self, t: float, q) -> None:
        msg = OdometryMsg()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
        set_planar_pose(msg.pose.pose, *q)
        self.odom_pub.publish(msg)


class Harness(PrivateRos):
    def __init__(self, make: Callable[..., Node], params: dict, ready: Callable[[Harness], bool]) -> None:
        super().__init__(DOMAIN)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = self.add(make(context=self.context, parameter_overrides=overrides))
        self.feed = self.add(Feeder(self.context))
        self.start()
        assert wait_for(lambda: ready(self)), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[..., Harness]]:
    yield from closing_factory(Harness)


def _matched(pub, n: int = 1) -> bool:
    return pub.get_subscription_count() >= n


def sim_run(n: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Wheel positions and ground-truth postures of the kinematic simulator under piecewise (v, omega)."""
    rng = np.random.default_rng(7)
    base = MobileBase.from_robot("diffdrive")
    W, Q = [base.wheel_position.copy()], [base.q.copy()]
    for k in range(n):
        if k % 10 == 0:
            v, w = rng.uniform(-0.8, 0.8), (0.0 if k % 30 == 0 else rng.uniform(-2, 2))
        base.step(v, w, TS)
        W.append(base.wheel_position.copy())
        Q.append(base.q.copy())
    return W, Q


# --------------------------------------------------------------------------------------------- odometry
def test_odometry_node_matches_pure_odometry_and_ground_truth(harness) -> None:
    h = harness(OdometryNode, {"method": "exact", "wheel_noise": 1e-3},
                lambda h: _matched(h.feed.js_pub) and _matched(h.node.pub, 1))
    W, Q = sim_run(120)
    for k, w in enumerate(W):
        h.feed.wheels(k * TS, w[0], w[1])
    assert wait_for(lambda: len(h.feed.odom) == len(W)), f"{len(h.feed.odom)} odom for {len(W)} states"
    pure = mb.Odometry(R_WHEEL, AXLE, "exact", wheel_noise=1e-3)
    for k, msg in enumerate(h.feed.odom):
        assert rosutil.stamp_ns(msg.header.stamp) == rosutil.stamp_ns(rosutil.s_to_stamp(k * TS))
        assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
        if k:
            d = W[k] - W[k - 1]
            pure.update(d[0], d[1])
        x, y, th = planar_pose(msg.pose.pose)
        np.testing.assert_allclose([x, y], pure.q[:2], atol=SAME_TOL)
        assert mb.wrap_angle(th - pure.q[2]) == pytest.approx(0.0, abs=SAME_TOL)
        np.testing.assert_allclose([x, y], Q[k][:2], atol=EXACT_TOL)
        cov = np.array(msg.pose.covariance).reshape(6, 6)
        np.testing.assert_allclose(cov[np.ix_((0, 1, 5), (0, 1, 5))], pure.P, atol=SAME_TOL)
    # twist of the last interval: the commanded (v, omega) recovered from the encoder increments
    d = (W[-1] - W[-2]) / TS
    v, w = mb.wheels_to_unicycle(d[0], d[1], R_WHEEL, AXLE)
    last = h.feed.odom[-1].twist.twist
    assert (last.linear.x, last.angular.z) == (pytest.approx(v, abs=1e-9), pytest.approx(w, abs=1e-9))


def test_odometry_node_repeated_stamp_and_bad_states(harness) -> None:
    h = harness(OdometryNode, {"method": "runge_kutta"}, lambda h: _matched(h.feed.js_pub) and _matched(h.node.pub))
    h.feed.wheels(0.0, 0.0, 0.0)
    h.feed.wheels(TS, 1.0, 0.5)
    assert wait_for(lambda: len(h.feed.odom) == 2)
    first = planar_pose(h.feed.odom[1].pose.pose)
    h.feed.wheels(TS, 1.0, 0.5)  # the same state again
    h.feed.wheels(TS, 7.0, 0.5)  # same stamp, other content: still the same answer (never integrated twice)
    assert wait_for(lambda: len(h.feed.odom) == 4)
    assert planar_pose(h.feed.odom[2].pose.pose) == first == planar_pose(h.feed.odom[3].pose.pose)
    assert h.node.n_repeated == 2
    # bad states: NaN, missing wheel, older stamp, huge increment -> rejected, nothing published
    h.feed.wheels(2 * TS, math.nan, 0.0)
    h.feed.wheels(2 * TS, 1.0, 0.5, names=("a", "b"))
    h.feed.wheels(0.5 * TS, 1.0, 0.5)
    h.feed.wheels(2 * TS, 1e5, 0.5)
    assert wait_for(lambda: h.node.n_rejected == 4), f"rejected {h.node.n_rejected}"
    assert len(h.feed.odom) == 4
    # and the node carries on from the last good state
    h.feed.wheels(2 * TS, 1.2, 0.7)
    assert wait_for(lambda: len(h.feed.odom) == 5)
    pure = mb.Odometry(R_WHEEL, AXLE, "runge_kutta")
    pure.update(1.0, 0.5)
    pure.update(0.2, 0.2)
    np.testing.assert_allclose(planar_pose(h.feed.odom[4].pose.pose)[:2], pure.q[:2], atol=SAME_TOL)


def test_odometry_node_refuses_bad_parameters() -> None:
    ros = PrivateRos(DOMAIN)
    try:
        with pytest.raises(ParameterError, match="method"):
            OdometryNode(context=ros.context, parameter_overrides=[Parameter("method", value="midpoint")])
        with pytest.raises(ParameterError, match="initial_pose"):
            OdometryNode(context=ros.context, parameter_overrides=[Parameter("initial_pose", value=[1.0, 2.0])])
    finally:
        ros.close()


# ------------------------------------------------------------------------------------------- controller
def _cmd(msg: TwistStamped) -> tuple[float, float]:
    return msg.twist.linear.x, msg.twist.angular.z


def test_controller_posture_regulation_equals_pure_law(harness) -> None:
    h = harness(MobileControllerNode, {"law": "posture_regulation", "gains.k1": 1, "gains.k2": 3.0},
                lambda h: _matched(h.feed.odom_pub) and _matched(h.node.pub) and _matched(h.feed.goal_pub))
    poses = [(-1.0, 1.0, 0.0), (0.5, -0.3, 2.0), (0.0, 0.2, -1.0)]
    h.feed.pose(0.0, poses[0])  # no goal yet: zero command, stamped
    assert wait_for(lambda: len(h.feed.cmd) == 1)
    assert _cmd(h.feed.cmd[0]) == (0.0, 0.0)
    goal = PoseStamped()
    goal.header.frame_id = "odom"
    set_planar_pose(goal.pose, 0.2, 0.1, 0.5)
    h.feed.goal_pub.publish(goal)
    assert wait_for(lambda: h.node.goal is not None)
    for k, q in enumerate(poses):
        h.feed.pose((k + 1) * TS, q)
    assert wait_for(lambda: len(h.feed.cmd) == 4)
    law = mb.PostureRegulation(mb.PostureRegulationGains(k1=1.0, k2=3.0))
    ref = mb.MobileReference((0.2, 0.1, 0.5))
    for k, q in enumerate(poses):
        msg = h.feed.cmd[k + 1]
        assert rosutil.stamp_ns(msg.header.stamp) == rosutil.stamp_ns(rosutil.s_to_stamp((k + 1) * TS))
        assert msg.header.frame_id == "base_link"
        np.testing.assert_allclose(_cmd(msg), law.step(0.0, np.array(q), ref), atol=SAME_TOL)
    # bad inputs rejected, never applied
    bad = PoseStamped()
    bad.header.frame_id = "map"
    h.feed.goal_pub.publish(bad)
    h.feed.pose(1.0, (math.nan, 0.0, 0.0))
    assert wait_for(lambda: h.node.n_rejected == 2)
    assert len(h.feed.cmd) == 4
    np.testing.assert_allclose(h.node.goal, [0.2, 0.1, 0.5], atol=SAME_TOL)


def test_controller_tracks_a_plan_with_the_pure_law(harness) -> None:
    h = harness(MobileControllerNode, {"law": "tracking_nonlinear", "wheel_speed_limit": 20.0},
                lambda h: _matched(h.feed.odom_pub) and _matched(h.node.pub) and _matched(h.feed.plan_pub))
    tp = pm.time_path(pm.CartesianPolynomialPath((0, 0, 0), (2, 1, math.pi / 2), 1.0), 0.5, 1.0, 0.05)
    t0 = 1.0
    plan = Path()
    plan.header.frame_id = "odom"
    for tj, qj in zip(tp.t, tp.q, strict=True):
        ps = PoseStamped()
        ps.header.stamp = rosutil.s_to_stamp(t0 + float(tj))
        set_planar_pose(ps.pose, *qj)
        plan.poses.append(ps)
    h.feed.plan_pub.publish(plan)
    assert wait_for(lambda: h.node.path is not None)
    times = [t0 + 0.3, t0 + 2.02, t0 + 5.0, t0 + tp.duration + 1.0]  # the last one: after the end
    poses = [(0.01, -0.02, 0.05), (0.3, 0.05, 0.4), (1.2, 0.3, 1.0), (1.9, 1.05, 1.5)]
    for t, q in zip(times, poses, strict=True):
        h.feed.pose(t, q)
    assert wait_for(lambda: len(h.feed.cmd) == 4)
    path = mb.PathReference(t0 + tp.t, tp.q)
    law, hold, ref = mb.NonlinearTracking(), mb.PostureRegulation(), mb.MobileReference()
    for k, (t, q) in enumerate(zip(times, poses, strict=True)):
        inside = path.at(t, ref)
        want = (law if inside else hold).step(t, np.array(q), ref)
        want = mb.saturate_wheel_speeds(*want, R_WHEEL, AXLE, 20.0)[:2]
        np.testing.assert_allclose(_cmd(h.feed.cmd[k]), want, atol=1e-9)  # poses through quaternions: ~1e-15 rad
    # a goal is refused for a tracking law; a non-monotone plan is refused
    h.feed.goal_pub.publish(PoseStamped())
    plan.poses[3].header.stamp = plan.poses[1].header.stamp
    h.feed.plan_pub.publish(plan)
    assert wait_for(lambda: h.node.n_rejected == 2)


def test_controller_waiting_for_its_plan_answers_the_first_odometry_with_it(harness) -> None:
    """wait_for_plan: odometry before the plan is left unanswered (the lockstep simulator waits), then answered
    with the plan's law as soon as the plan arrives: a late plan cannot start the robot late."""
    h = harness(MobileControllerNode, {"law": "tracking_nonlinear", "wait_for_plan": True},
                lambda h: _matched(h.feed.odom_pub) and _matched(h.node.pub) and _matched(h.feed.plan_pub))
    tp = pm.time_path(pm.CartesianPolynomialPath((0, 0, 0), (2, 1, math.pi / 2), 1.0), 0.5, 1.0, 0.05)
    h.feed.pose(0.0, (0.0, 0.0, 0.0))
    assert not wait_for(lambda: len(h.feed.cmd) > 0, timeout=0.5), "answered without a plan"
    plan = Path()
    plan.header.frame_id = "odom"
    for tj, qj in zip(tp.t, tp.q, strict=True):
        ps = PoseStamped()
        ps.header.stamp = rosutil.s_to_stamp(float(tj))
        set_planar_pose(ps.pose, *qj)
        plan.poses.append(ps)
    h.feed.plan_pub.publish(plan)
    assert wait_for(lambda: len(h.feed.cmd) == 1)
    assert rosutil.stamp_to_s(h.feed.cmd[0].header.stamp) == 0.0
    ref = mb.MobileReference()
    mb.PathReference(tp.t, tp.q).at(0.0, ref)
    want = mb.NonlinearTracking().step(0.0, np.zeros(3), ref)
    np.testing.assert_allclose(_cmd(h.feed.cmd[0]), want, atol=1e-9)
    assert np.hypot(*want) > 0.0  # the plan's law, not the zero command of "no plan"


def test_controller_refuses_bad_law_and_gains() -> None:
    ros = PrivateRos(DOMAIN)
    try:
        with pytest.raises(ParameterError, match="law"):
            MobileControllerNode(context=ros.context, parameter_overrides=[Parameter("law", value="pid")])
        with pytest.raises(ParameterError, match="k1"):
            MobileControllerNode(context=ros.context, parameter_overrides=[Parameter("gains.k1", value=-1.0)])
        with pytest.raises(ParameterError, match="scripted goal"):
            MobileControllerNode(context=ros.context, parameter_overrides=[
                Parameter("law", value="tracking_io"), Parameter("goal", value=[1.0, 0.0, 0.0])])
    finally:
        ros.close()


# ---------------------------------------------------------------------------------------------- planner
def test_planner_scripted_plan_equals_pure_timed_path(harness) -> None:
    params = {"start": [0.0, 0.0, 0.0], "goal": [2.0, 1.0, math.pi / 2], "v_max": 0.5, "omega_max": 1.0,
              "sample_period_s": 0.05, "start_time_s": 2.0}
    h = harness(MobilePlannerNode, params, lambda h: len(h.feed.plans) >= 1)
    msg = h.feed.plans[-1]
    tp = pm.time_path(pm.CartesianPolynomialPath((0, 0, 0), (2, 1, math.pi / 2), 1.0), 0.5, 1.0, 0.05)
    assert len(msg.poses) == tp.t.size and msg.header.frame_id == "odom"
    t = np.array([rosutil.stamp_to_s(p.header.stamp) for p in msg.poses])
    np.testing.assert_allclose(t, 2.0 + tp.t, atol=1e-9)  # stamps are integer ns
    q = np.array([planar_pose(p.pose) for p in msg.poses])
    np.testing.assert_allclose(q[:, :2], tp.q[:, :2], atol=SAME_TOL)
    np.testing.assert_allclose(np.cos(q[:, 2] - tp.q[:, 2]), 1.0, atol=SAME_TOL)
    np.testing.assert_allclose(q[-1], [2.0, 1.0, math.pi / 2], atol=EXACT_TOL)


def test_planner_goal_topic_from_odom_start_and_refusals(harness) -> None:
    h = harness(MobilePlannerNode, {"method": "chained"},
                lambda h: _matched(h.feed.odom_pub) and _matched(h.feed.pgoal_pub))
    h.feed.pose(3.0, (0.0, 0.0, 0.0))
    assert wait_for(lambda: h.node.odom_q is not None)
    goal = PoseStamped()
    goal.header.frame_id = "odom"
    set_planar_pose(goal.pose, 1.0, 0.5, math.pi / 2)
    h.feed.pgoal_pub.publish(goal)
    assert wait_for(lambda: len(h.feed.plans) == 1)
    msg = h.feed.plans[0]
    assert rosutil.stamp_to_s(msg.poses[0].header.stamp) == pytest.approx(3.0, abs=1e-9)  # starts at the odom time
    np.testing.assert_allclose(planar_pose(msg.poses[-1].pose), [1.0, 0.5, math.pi / 2], atol=EXACT_TOL)
    set_planar_pose(goal.pose, 1.0, 0.5, 0.0)  # the same heading: the chained family cannot steer it
    h.feed.pgoal_pub.publish(goal)
    goal.header.frame_id = "map"
    h.feed.pgoal_pub.publish(goal)
    assert wait_for(lambda: h.node.n_rejected == 2)
    assert len(h.feed.plans) == 1


def test_planner_figure_eight_from_the_start(harness) -> None:
    params = {"method": "eight", "start": [1.0, 2.0, 0.0], "eight_size": 0.8, "eight_period_s": 12.0,
              "sample_period_s": 0.1, "v_max": 1.0, "omega_max": 3.0}
    h = harness(MobilePlannerNode, params, lambda h: len(h.feed.plans) >= 1)
    tp = pm.figure_eight(0.8, 12.0, 0.1, (1.0, 2.0))
    q = np.array([planar_pose(p.pose) for p in h.feed.plans[-1].poses])
    np.testing.assert_allclose(q[:, :2], tp.q[:, :2], atol=SAME_TOL)


def test_planner_refuses_infeasible_scripted_goal() -> None:
    ros = PrivateRos(DOMAIN)
    try:
        with pytest.raises(ParameterError, match="at least"):
            MobilePlannerNode(context=ros.context, parameter_overrides=[
                Parameter("start", value=[0.0, 0.0, 0.0]), Parameter("goal", value=[2.0, 1.0, 1.5]),
                Parameter("duration_s", value=0.1)])
        with pytest.raises(ParameterError, match="lengthen"):
            MobilePlannerNode(context=ros.context, parameter_overrides=[
                Parameter("method", value="eight"), Parameter("start", value=[0.0, 0.0, 0.0]),
                Parameter("eight_period_s", value=1.0)])
    finally:
        ros.close()


def test_launcher_sees_the_law_dependent_gains() -> None:
    """Scenario validation builds the gains class of the chosen law (as for the arm controller)."""
    from rc2_bringup.scenario import param_groups
    from rc2_sim.nodes import mobile_host

    groups, complete = param_groups("rc2_control.nodes.mobile_controller_node", {"law": "tracking_io"})
    assert complete and ("gains.", mb.IoTrackingGains) in groups
    groups, _ = param_groups("rc2_control.nodes.mobile_controller_node", {})
    assert ("gains.", mb.PostureRegulationGains) in groups  # the default law's
    for module in ("rc2_control.nodes.odometry_node", "rc2_planning.nodes.mobile_planner_node"):
        assert param_groups(module, {})[1]
    assert set(mobile_host.PARAMETER_GROUPS) == {"mobile.", "scan."}
