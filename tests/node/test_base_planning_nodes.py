"""Base-side planning nodes in-process: ``reactive_apf``, ``map_publisher``, ``motion_planner`` (unicycle RRT, OMPL).

Oracles: the pure layer on the same inputs (rc2_planning.potential.reactive_command,
rc2_planning.rrt.UnicycleRRT + timed_unicycle with the same seed, the dense check of the OMPL
backend's arm path), and hand-written grids. Domain key 1120.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import LaserScan
from trajectory_msgs.msg import JointTrajectory

from rc2_control.nodes._mobile_msgs import planar_pose, set_planar_pose
from rc2_core import rosutil
from rc2_planning.cspace import Circle, torus_difference
from rc2_planning.motion_problems import (
    FIG_S12_3_GOAL,
    FIG_S12_3_START,
    FIG_S12_4_BOUNDS,
    FIG_S12_4_GOAL,
    FIG_S12_4_START,
    fig_s12_3_obstacles,
    fig_s12_4_obstacles,
    planar_2r_arm,
)
from rc2_planning.nodes.map_publisher_node import MapPublisherNode
from rc2_planning.nodes.motion_planner_node import MotionPlannerNode
from rc2_planning.nodes.reactive_apf_node import ReactiveApfNode
from rc2_planning.potential import ReactiveParams, reactive_command, simulate_scan
from rc2_planning.rrt import UnicycleRRT, timed_unicycle
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(1120)
use_domain(DOMAIN)

WAIT_S = 20.0  # discovery + one plan on a loaded 2-core machine
QUIET_S = 1.0  # how long "nothing was answered" is watched
wait_for = waiter(WAIT_S)
F32 = 1e-6  # [m/s, rad/s] LaserScan ranges are float32: the command moves by ~1e-7 relative
DENSE = 0.01  # [rad]

CYLINDERS = {  # fig_s12_4_obstacles() as the simulator's parameters
    "obstacles": ["a", "b", "c"],
    "obstacle.a.shape": "cylinder", "obstacle.a.position": [1.5, 0.0, 0.25], "obstacle.a.radius": 0.4,
    "obstacle.b.shape": "cylinder", "obstacle.b.position": [2.8, 0.9, 0.25], "obstacle.b.radius": 0.35,
    "obstacle.c.shape": "cylinder", "obstacle.c.position": [2.8, -0.9, 0.25], "obstacle.c.radius": 0.35,
}


class Probe(Node):
    def __init__(self, context: Context) -> None:
        super().__init__("base_probe", context=context)
        self.cmds: list[TwistStamped] = []
        self.paths: list[Path] = []
        self.maps: list[OccupancyGrid] = []
        self.trajs: list[JointTrajectory] = []
        self.diags: list[DiagnosticStatus] = []
        self.create_subscription(TwistStamped, "cmd_vel", self.cmds.append, rosutil.RECORDED_STREAM_QOS)
        self.create_subscription(Path, "plan", self.paths.append, rosutil.LATCHED_QOS)
        self.create_subscription(OccupancyGrid, "map", self.maps.append, rosutil.LATCHED_QOS)
        self.create_subscription(JointTrajectory, "joint_trajectory", self.trajs.append, rosutil.LATCHED_QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics", lambda m: self.diags.extend(m.status), 10)
        self.odom_pub = self.create_publisher(Odometry, "odom", rosutil.STATE_QOS)
        self.scan_pub = self.create_publisher(LaserScan, "scan", 10)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)


class Harness(PrivateRos):
    def __init__(self, make: Callable[..., Node], params: dict[str, Any]) -> None:
        super().__init__(DOMAIN, stop_first=True)
        self.probe = Probe(self.context)
        try:
            self.node: Any = make(context=self.context,
                                  parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        except Exception:
            self.probe.destroy_node()
            self.close()
            raise
        self.add(self.node)
        self.add(self.probe)
        self.start()


@pytest.fixture
def harness() -> Iterator[Callable[..., Harness]]:
    yield from closing_factory(Harness)


def _odom(t: float, pose: tuple[float, float, float]) -> Odometry:
    m = Odometry()
    m.header.stamp = rosutil.s_to_stamp(t)
    m.header.frame_id, m.child_frame_id = "odom", "base_link"
    set_planar_pose(m.pose.pose, *pose)
    return m


ANGLES = -math.pi + 2.0 * math.pi / 360 * np.arange(360)


def _scan(t: float, ranges: np.ndarray) -> LaserScan:
    m = LaserScan()
    m.header.stamp = rosutil.s_to_stamp(t)
    m.header.frame_id = "base_link"
    m.angle_min, m.angle_increment = -math.pi, 2.0 * math.pi / 360
    m.angle_max = m.angle_min + 359 * m.angle_increment
    m.range_min, m.range_max = 0.05, 10.0
    m.ranges = [float(r) for r in ranges]
    return m


def test_reactive_apf_answers_each_state_with_the_pure_command(harness) -> None:  # type: ignore[no-untyped-def]
    h = harness(ReactiveApfNode, {"goal": [4.0, 0.0], "kr": 0.05})
    pr = h.probe
    assert wait_for(lambda: pr.odom_pub.get_subscription_count() >= 1 and pr.scan_pub.get_subscription_count() >= 1)
    obs = (Circle((1.0, 0.2), 0.3),)
    p = ReactiveParams(kr=0.05)
    for k, pose in enumerate([(0.0, 0.0, 0.0), (0.3, -0.05, 0.2), (0.5, -0.2, 0.6)]):
        t = 0.01 * (k + 1)
        ranges = simulate_scan(pose, obs, ANGLES, 10.0)
        pr.odom_pub.publish(_odom(t, pose))  # odom first: the node waits for the scan of the same state
        assert not wait_for(lambda k=k: len(pr.cmds) > k, 0.3)
        pr.scan_pub.publish(_scan(t, ranges))
        assert wait_for(lambda k=k: len(pr.cmds) == k + 1)
        cmd = pr.cmds[-1]
        assert rosutil.stamp_to_s(cmd.header.stamp) == pytest.approx(t, abs=1e-9)
        v, w, _f = reactive_command(pose, (4.0, 0.0), ANGLES, np.asarray(ranges, dtype=np.float32), p)
        assert cmd.twist.linear.x == pytest.approx(v, abs=F32) and cmd.twist.angular.z == pytest.approx(w, abs=F32)
    # malformed scans and odometry: rejected (WARN on /diagnostics, as every node), no command, the node carries on
    n = len(pr.cmds)
    bad = _scan(0.04, np.ones(360))
    bad.angle_increment = float("nan")
    pr.scan_pub.publish(bad)
    pr.odom_pub.publish(_odom(0.04, (float("nan"), 0.0, 0.0)))
    assert wait_for(lambda: h.node.n_rejected == 2)
    assert wait_for(lambda: any(d.level == DiagnosticStatus.WARN and "reactive_apf" in d.name for d in pr.diags))
    assert not wait_for(lambda: len(pr.cmds) > n, QUIET_S)
    pr.scan_pub.publish(_scan(0.05, np.full(360, np.inf)))
    pr.odom_pub.publish(_odom(0.05, (0.0, 0.0, 0.0)))
    assert wait_for(lambda: len(pr.cmds) == n + 1)
    assert pr.cmds[-1].twist.linear.x == pytest.approx(0.5)  # free space: attractive only, saturated at v_max


def test_reactive_apf_refuses_a_missing_goal() -> None:
    ros = PrivateRos(DOMAIN)
    try:
        with pytest.raises(rosutil.ParameterError, match="goal"):
            ReactiveApfNode(context=ros.context)
    finally:
        ros.close()


def test_map_publisher_latches_the_grid(harness) -> None:  # type: ignore[no-untyped-def]
    rows = ["..#", "?.."]
    h = harness(MapPublisherNode, {"rows": rows, "resolution": 0.25, "origin": [-1.0, 2.0]})
    assert wait_for(lambda: len(h.probe.maps) == 1)  # latched: the probe, created first, still gets it
    m = h.probe.maps[0]
    assert (m.info.width, m.info.height, m.info.resolution) == (3, 2, 0.25)
    assert (m.info.origin.position.x, m.info.origin.position.y) == (-1.0, 2.0)
    assert list(m.data) == [0, 0, 100, -1, 0, 0]


def test_motion_planner_unicycle_rrt_plan_is_the_pure_one(harness) -> None:  # type: ignore[no-untyped-def]
    params = {**CYLINDERS, "mode": "base", "base_planner": "unicycle_rrt", "seed": 4, "max_iterations": 4000,
              "robot_radius": 0.3, "bounds": list(FIG_S12_4_BOUNDS), "goal_tolerance": 0.2,
              "sample_period_s": 0.01, "start_time_s": 0.01, "start_gate": True,
              "start.position": FIG_S12_4_START.tolist(), "goal.position": FIG_S12_4_GOAL.tolist()}
    h = harness(MotionPlannerNode, params)
    assert wait_for(lambda: len(h.probe.paths) == 1), h.node.last_reason
    # the start gate opened once the plan was out: joint_states subscribed
    assert any(s.topic_name == "/joint_states" for s in h.node.subscriptions)
    msg = h.probe.paths[0]
    assert msg.header.frame_id == "odom"
    q = np.array([planar_pose(ps.pose) for ps in msg.poses])
    t = np.array([rosutil.stamp_to_s(ps.header.stamp) for ps in msg.poses])
    v, w = 0.5, 1.0
    rrt = UnicycleRRT(fig_s12_4_obstacles(), FIG_S12_4_BOUNDS, 0.3,
                      [(v, 0.0), (v, w), (v, -w), (-v, 0.0), (-v, w), (-v, -w)], 1.0, check_step=0.01)
    t_ref, q_ref = timed_unicycle(rrt.plan(FIG_S12_4_START, FIG_S12_4_GOAL, np.random.default_rng(4), 4000, 0.2,
                                           0.1), 0.01)
    assert np.allclose(t, 0.01 + t_ref, atol=1e-9) and np.allclose(q[:, :2], q_ref[:, :2], atol=1e-9)
    # a goal inside a cylinder: refused on /diagnostics, nothing published
    goal = PoseStamped()
    goal.pose.position.x, goal.pose.position.y = 1.5, 0.1
    h.probe.goal_pub.publish(goal)
    assert wait_for(lambda: h.node.n_refused == 1) and "collision" in h.node.last_reason
    assert not wait_for(lambda: len(h.probe.paths) > 1, QUIET_S)


def test_motion_planner_ompl_backend_plans_a_collision_free_arm_path(harness) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("ompl")  # the test extra installs it
    params = {"obstacles": ["disc", "small", "left", "top"],
              "obstacle.disc.shape": "sphere", "obstacle.disc.position": [1.3, 0.0, 0.5], "obstacle.disc.radius": 0.2,
              "obstacle.small.shape": "sphere", "obstacle.small.position": [0.5, 0.0, 0.2],
              "obstacle.small.radius": 0.1,
              "obstacle.left.shape": "box", "obstacle.left.position": [-1.2, 0.0, -0.5],
              "obstacle.left.size": [0.3, 0.2, 0.5],
              "obstacle.top.shape": "box", "obstacle.top.position": [0.9, 0.0, 1.35],
              "obstacle.top.size": [0.5, 0.2, 0.3],
              "planner": "ompl_rrtconnect", "ompl_time_limit_s": 10.0,
              "start.position": FIG_S12_3_START.tolist(), "goal.position": FIG_S12_3_GOAL.tolist()}
    h = harness(MotionPlannerNode, params)
    assert wait_for(lambda: len(h.probe.trajs) == 1), h.node.last_reason
    q = np.array([list(p.positions) for p in h.probe.trajs[0].points])
    assert np.allclose(q[0], FIG_S12_3_START, atol=1e-9)
    assert np.allclose(torus_difference(q[-1], FIG_S12_3_GOAL), 0.0, atol=1e-9)
    assert planar_2r_arm(fig_s12_3_obstacles()).path_free(q, DENSE)


EVIL = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 5e-324, 0.0, -0.0, 1.0, -3.0]


def test_reactive_apf_survives_garbage_and_never_sends_a_non_finite_command(harness) -> None:  # type: ignore[no-untyped-def]
    h = harness(ReactiveApfNode, {"goal": [4.0, 0.0]})
    pr = h.probe
    assert wait_for(lambda: pr.odom_pub.get_subscription_count() >= 1 and pr.scan_pub.get_subscription_count() >= 1)
    rng = np.random.default_rng(20261221)
    for k in range(40):
        t = 0.02 * (k + 1)
        sc = _scan(t, rng.choice(EVIL, size=int(rng.choice([0, 1, 2, 360, 5000]))))
        sc.angle_min, sc.angle_increment = float(rng.choice(EVIL)), float(rng.choice(EVIL))
        sc.range_min, sc.range_max = float(rng.choice(EVIL)), float(rng.choice(EVIL))
        od = _odom(t, (float(rng.choice(EVIL)), float(rng.choice(EVIL)), 0.0))
        od.pose.pose.orientation.z = float(rng.choice(EVIL))
        pr.scan_pub.publish(sc)
        pr.odom_pub.publish(od)
    t = 0.02 * 41
    pr.scan_pub.publish(_scan(t, simulate_scan((0.0, 0.0, 0.0), (Circle((1.0, 0.2), 0.3),), ANGLES, 10.0)))
    pr.odom_pub.publish(_odom(t, (0.0, 0.0, 0.0)))
    assert wait_for(lambda: any(abs(rosutil.stamp_to_s(c.header.stamp) - t) < 1e-9 for c in pr.cmds)), "no answer"
    assert all(math.isfinite(c.twist.linear.x) and math.isfinite(c.twist.angular.z) for c in pr.cmds)
