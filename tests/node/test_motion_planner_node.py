"""The ``motion_planner`` node in-process: scripted and topic goals, obstacles from parameters and a map, refusals.

Oracles: the same obstacles checked by the pure layer (dense check every 0.01 rad of the published
samples), the goal angles, the URDF velocity limit, BFS lengths of the grid path. Domain key 240.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from rc2_core import rosutil
from rc2_planning.cspace import Polygon, torus_difference
from rc2_planning.motion_problems import FIG_S12_3_GOAL, FIG_S12_3_START, fig_s12_3_obstacles, planar_2r_arm
from rc2_planning.nodes.motion_planner_node import MotionPlannerNode
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(240, 2)
use_domain(DOMAIN)

WAIT_S = 15.0  # discovery + one plan (PRM build, shortcut, timing) on a loaded 2-core machine
QUIET_S = 1.0  # how long "nothing was published" is watched after a refusal (latched: would arrive at once)
GOAL_EXACT = 1e-9  # the last sample is the goal angle (modulo 2 pi) up to round-off
DENSE = 0.01  # [rad]
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S)

# the Fig. S12.3 obstacles as the simulator's parameters (sections by y = 0 equal fig_s12_3_obstacles())
OBSTACLE_PARAMS = {
    "obstacles": ["disc", "small", "left", "top"],
    "obstacle.disc.shape": "sphere", "obstacle.disc.position": [1.3, 0.0, 0.5], "obstacle.disc.radius": 0.2,
    "obstacle.small.shape": "sphere", "obstacle.small.position": [0.5, 0.0, 0.2], "obstacle.small.radius": 0.1,
    "obstacle.left.shape": "box", "obstacle.left.position": [-1.2, 0.0, -0.5], "obstacle.left.size": [0.3, 0.2, 0.5],
    "obstacle.top.shape": "box", "obstacle.top.position": [0.9, 0.0, 1.35], "obstacle.top.size": [0.5, 0.2, 0.3],
}


class Listener(Node):
    def __init__(self, context: Context) -> None:
        super().__init__("motion_listener", context=context)
        self.trajs: list[JointTrajectory] = []
        self.paths: list[Path] = []
        self.diags: list[DiagnosticStatus] = []
        self.create_subscription(JointTrajectory, "joint_trajectory", self.trajs.append, rosutil.LATCHED_QOS)
        self.create_subscription(Path, "plan", self.paths.append, rosutil.LATCHED_QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics",
                                 lambda m: self.diags.extend(s for s in m.status if "motion_planner" in s.name), 10)
        self.goal_pub = self.create_publisher(JointState, "planner/joint_goal", 10)
        self.pose_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.map_pub = self.create_publisher(OccupancyGrid, "map", rosutil.LATCHED_QOS)


class Harness(PrivateRos):
    def __init__(self, params: dict) -> None:
        super().__init__(DOMAIN, stop_first=True)
        listener = Listener(self.context)
        try:
            self.node = MotionPlannerNode(context=self.context,
                                          parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        except Exception:
            listener.destroy_node()
            self.close()
            raise
        self.add(self.node)
        self.listener = self.add(listener)
        self.start()
        assert wait_for(lambda: self.listener.goal_pub.get_subscription_count() >= 1
                        or self.listener.pose_pub.get_subscription_count() >= 1), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[[dict], Harness]]:
    yield from closing_factory(Harness)


def _q(msg: JointTrajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    q = np.array([list(p.positions) for p in msg.points])
    qd = np.array([list(p.velocities) for p in msg.points])
    return t, q, qd


@pytest.mark.parametrize("law", ["quintic", "spline"])
def test_scripted_prm_goal_is_collision_free(harness, law: str) -> None:
    h = harness({**OBSTACLE_PARAMS, "planner": "prm", "samples": 150, "seed": 3, "timing_law": law,
                 "start.position": FIG_S12_3_START.tolist(), "goal.position": FIG_S12_3_GOAL.tolist(),
                 "sample_period_s": 0.005})
    assert wait_for(lambda: len(h.listener.trajs) == 1), f"no trajectory: {h.node.last_reason}"
    msg = h.listener.trajs[0]
    assert list(msg.joint_names) == JOINTS
    t, q, qd = _q(msg)
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert np.allclose(q[0], FIG_S12_3_START, atol=GOAL_EXACT)
    assert np.allclose(torus_difference(q[-1], FIG_S12_3_GOAL), 0.0, atol=GOAL_EXACT)
    assert np.allclose(qd[0], 0.0) and np.allclose(qd[-1], 0.0)
    assert np.all(np.abs(qd) <= 10.0 * (1 + 1e-3))  # URDF velocity limit (spline: scaled on a 4000-point grid)
    arm = planar_2r_arm(fig_s12_3_obstacles())
    assert arm.path_free(q, DENSE)  # the published samples, joined and checked every 0.01 rad
    assert wait_for(lambda: len(h.listener.paths) == 1)
    assert len(h.listener.paths[0].poses) >= 2


def test_bad_goals_are_refused_without_publishing(harness) -> None:
    h = harness({**OBSTACLE_PARAMS, "planner": "rrt_connect", "start.position": FIG_S12_3_START.tolist()})
    lst = h.listener

    def goal(pos: list[float], names: list[str] = JOINTS) -> None:
        msg = JointState()
        msg.name = list(names)
        msg.position = [float(v) for v in pos]
        lst.goal_pub.publish(msg)

    inside = [math.atan2(0.5, 1.3), 0.0]  # link 1 points at the disc
    for bad, names, reason in (([0.5, float("nan")], JOINTS, "finite"), ([0.5], ["joint1"], "joint names"),
                               ([0.5, 9.0], JOINTS, "joint limits"), (inside, JOINTS, "inside an obstacle")):
        n = h.node.n_refused
        goal(bad, names)
        assert wait_for(lambda n=n: h.node.n_refused == n + 1), f"{bad} not refused"
        assert reason in h.node.last_reason, h.node.last_reason
        assert wait_for(lambda r=reason: any(d.level == DiagnosticStatus.ERROR and r in d.message for d in lst.diags))
    assert not wait_for(lambda: len(lst.trajs) > 0, QUIET_S)
    goal(FIG_S12_3_GOAL.tolist())
    assert wait_for(lambda: len(lst.trajs) == 1), h.node.last_reason


def test_unreachable_goal_is_refused(harness) -> None:
    """Three discs cut C_free in three components (003 Fig. S12.2): no plan between them, an error, no crash."""
    discs = {"obstacles": ["a", "b", "c"]}
    for name, deg in zip("abc", (90.0, 210.0, 330.0)):
        discs.update({f"obstacle.{name}.shape": "sphere", f"obstacle.{name}.radius": 0.1,
                      f"obstacle.{name}.position": [0.5 * math.cos(math.radians(deg)), 0.0,
                                                    0.5 * math.sin(math.radians(deg))]})
    h = harness({**discs, "planner": "rrt_connect", "max_iterations": 300,
                 "start.position": [math.radians(30.0), 0.0]})
    msg = JointState()
    msg.name = JOINTS
    msg.position = [math.radians(150.0), 0.0]
    h.listener.goal_pub.publish(msg)
    assert wait_for(lambda: h.node.n_refused == 1)
    assert "no collision-free path" in h.node.last_reason
    assert not wait_for(lambda: len(h.listener.trajs) > 0, QUIET_S)


def _grid(cells: np.ndarray, res: float = 0.5) -> OccupancyGrid:
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.resolution = res
    m.info.height, m.info.width = cells.shape
    m.data = [100 if v else 0 for v in cells.ravel().tolist()]
    return m


def test_base_mode_grid_path_and_empty_map(harness) -> None:
    h = harness({"mode": "base", "start.position": [0.25, 0.25]})
    lst = h.listener
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.y = 3.25, 3.25
    lst.pose_pub.publish(pose)  # no map yet
    assert wait_for(lambda: "no map" in h.node.last_reason)
    lst.map_pub.publish(_grid(np.zeros((0, 0), dtype=bool)))
    assert wait_for(lambda: "empty" in h.node.last_reason)
    occ = np.zeros((7, 7), dtype=bool)
    occ[3, 0:6] = True  # a wall with a gap at the right
    lst.map_pub.publish(_grid(occ))
    assert wait_for(lambda: h.node.map_msg is not None and h.node.map_msg.info.width == 7)
    pose.pose.position.x, pose.pose.position.y = 0.25, 3.25  # cell (row 6, column 0), beyond the wall
    lst.pose_pub.publish(pose)
    assert wait_for(lambda: len(lst.paths) == 1), h.node.last_reason
    cells = [(round(p.pose.position.y / 0.5 - 0.5), round(p.pose.position.x / 0.5 - 0.5)) for p in lst.paths[0].poses]
    assert cells[0] == (0, 0) and cells[-1] == (6, 0)
    # 2-adjacency BFS length: 6 diagonal-or-straight steps to the gap at column 6, then 6 back: 12 moves
    assert len(cells) - 1 == 12
    n = h.node.n_refused
    pose.pose.position.x, pose.pose.position.y = 0.25, 1.75  # cell (3, 0): the wall
    lst.pose_pub.publish(pose)
    assert wait_for(lambda: h.node.n_refused == n + 1) and "inside an obstacle" in h.node.last_reason


def test_arm_obstacles_from_a_map(harness) -> None:
    """OccupancyGrid obstacles in the arm's plane (x-y of the map = world x-z): cells become square obstacles."""
    h = harness({"planner": "rrt_connect", "start.position": FIG_S12_3_START.tolist()})
    lst = h.listener
    occ = np.zeros((40, 40), dtype=bool)  # 0.1 m cells from (-2, -2): x = -2 + 0.1 (col + 0.5)
    occ[24:26, 32:34] = True  # the square [1.2, 1.4] x [0.4, 0.6] around (1.3, 0.5)
    grid = _grid(occ, res=0.1)
    grid.info.origin.position.x = grid.info.origin.position.y = -2.0
    lst.map_pub.publish(grid)
    assert wait_for(lambda: h.node.map_msg is not None)
    msg = JointState()
    msg.name = JOINTS
    msg.position = [math.atan2(0.5, 1.3), 0.0]  # the outstretched arm points through the square
    lst.goal_pub.publish(msg)
    assert wait_for(lambda: h.node.n_refused == 1) and "inside an obstacle" in h.node.last_reason
    msg.position = FIG_S12_3_GOAL.tolist()
    lst.goal_pub.publish(msg)
    assert wait_for(lambda: len(lst.trajs) == 1), h.node.last_reason
    _, q, _ = _q(lst.trajs[0])
    square = planar_2r_arm((Polygon.box((1.3, 0.5), (0.2, 0.2)),))
    assert square.path_free(q, DENSE)
    assert not square.is_free(np.array([math.atan2(0.5, 1.3), 0.0]))
