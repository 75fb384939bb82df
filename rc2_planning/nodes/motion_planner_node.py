"""``motion_planner`` node: obstacles + goal in, collision-free plan and timed joint trajectory out.

Thin wrapper of rc2_planning.cspace / prm / rrt / pathtools / navfn (003 ch. 12).

Arm mode (``mode: arm``, planar revolute arms such as planar_2r):

- obstacles from parameters ``obstacles: [names]`` + ``obstacle.<name>.*`` (the simulator's
  ``obstacle.<name>.*`` fields: box, sphere or cylinder in the world; their sections by the arm's
  plane y = 0 become polygons and discs), and/or from ``map`` (nav_msgs/OccupancyGrid, transient-local;
  its x-y plane is the arm's x-z plane and every cell >= ``occupied_threshold`` is a square obstacle);
- goal from ``goal.position`` (scripted) or ``planner/joint_goal`` (sensor_msgs/JointState, names +
  positions; header.stamp = start time, 0 = on arrival);
- start from ``start.position``, else the latest ``joint_states``;
- planned with PRM, RRT or RRT-Connect on the configuration torus (d3 of 003 Problem 12.2), shortcut,
  and timed rest-to-rest per segment with ``timing_law`` at the minimum durations the velocity and
  acceleration limits allow (rc2_planning.pathtools.PathTrajectory), so the timed motion stays on the
  checked path; or (``timing_law: spline``) by a C2 spline through the waypoints, refined until its
  dense samples are collision-free (rc2_planning.pathtools.timed_spline).

Publishes ``joint_trajectory`` (trajectory_msgs/JointTrajectory with positions, velocities,
accelerations and time_from_start every ``sample_period_s``, LATCHED_QOS, as ``trajectory_planner``),
``plan`` (nav_msgs/Path: the end effector along the motion, frame ``world``, LATCHED_QOS) and
``planner/cspace_path`` (trajectory_msgs/JointTrajectory: the geometric waypoints, no timing, LATCHED_QOS).

Base mode (``mode: base``): ``map`` (OccupancyGrid) + ``goal_pose`` (geometry_msgs/PoseStamped) from
``start.position`` (x, y) or the latest ``odom`` -> ``plan`` (nav_msgs/Path of cell centres in the
map frame) by descending the navigation function of the grid (2-adjacency).

Goals with the wrong size, NaN, beyond the joint limits, inside an obstacle, unreachable within the
budget, or (base) without a map or with an empty map get an ERROR on ``/diagnostics`` and a logged
reason, and nothing is published; the node carries on.

References:
    003 ch. 12 (Figs. S12.3, S12.7); docs/motion_planning.md; docs/architecture.md (topics, bad input).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rc2_control.model import RobotModel
from rc2_control.nodes._mobile_msgs import planar_pose, set_planar_pose
from rc2_core import rosutil
from rc2_core.params import param
from rc2_planning.cspace import Circle, Obstacle, PlanarArm, Polygon
from rc2_planning.navfn import UNREACHED, descend_grid, navigation_function
from rc2_planning.nodes.planner_node import joint_trajectory_msg
from rc2_planning.ompl_backend import OMPLPlanner, OMPLUnavailable
from rc2_planning.pathtools import PathTrajectory, shortcut, timed_spline
from rc2_planning.planner import Plan
from rc2_planning.prm import PRM, PlanResult, RoadmapParams
from rc2_planning.rrt import RRT, RRTConnect, TreeParams, UnicycleRRT, timed_unicycle
from rc2_planning.sync import SHAPES
from rc2_planning.timing import TimingLaw

PLANNERS = ("prm", "rrt", "rrt_connect", "ompl_prm", "ompl_rrt", "ompl_rrtconnect")
OMPL_NAMES = {"ompl_prm": "prm", "ompl_rrt": "rrt", "ompl_rrtconnect": "rrt_connect"}
BASE_PLANNERS = ("navigation_function", "unicycle_rrt")
OBSTACLE_SHAPES = ("box", "sphere", "cylinder")


@dataclass(frozen=True)
class MotionPlannerParams:
    """Top-level parameters of ``motion_planner``."""

    mode: str = param("arm", "arm (joint goals, PRM/RRT) or base (goal_pose, navigation function)",
                      choices=("arm", "base"))
    robot: str = param("planar_2r", "robot name in config/robots (arm mode)")
    planner: str = param("prm", "sampling planner", choices=PLANNERS)
    seed: int = param(0, "seed of the planner's random generator", low=0)
    samples: int = param(200, "PRM: configurations sampled", low=1, high=100000)
    max_neighbours: int = param(10, "PRM: connections tried per node", low=1, high=1000)
    max_distance: float = param(1.5, "PRM: longest edge (torus distance) [rad]", low=1e-3, high=10.0)
    max_iterations: int = param(3000, "RRT: samples before giving up", low=1, high=1000000)
    step_size: float = param(0.3, "RRT: longest extension [rad]", low=1e-3, high=10.0)
    goal_bias: float = param(0.1, "RRT: probability of sampling the goal", low=0.0, high=1.0)
    check_step: float = param(0.01, "dense collision-check step [rad] (arm) or [m] (unicycle_rrt)", low=1e-4,
                              high=0.01)
    clearance: float = param(0.03, "smallest link-obstacle distance allowed [m]", low=0.0, high=1.0)
    shortcut_attempts: int = param(100, "random shortcut attempts (0 = keep the raw path)", low=0, high=100000)
    timing_law: str = param("quintic", "rest-to-rest law of every path segment, or spline (C2 through the "
                            "waypoints, refined until collision-free)", choices=(*SHAPES, "spline"))
    velocity_limit: tuple[float, ...] = param((), "|qd| limit per joint [rad/s] (() = from the URDF)", low=1e-9)
    acceleration_limit: tuple[float, ...] = param((4.0,), "|qdd| limit per joint [rad/s^2] (() = none)", low=1e-9)
    sample_period_s: float = param(0.01, "time between trajectory points [s]", low=1e-4, high=10.0)
    start_time_s: float = param(0.0, "header.stamp of scripted trajectories [sim s] (0 = on arrival)", low=0.0)
    obstacles: tuple[str, ...] = param((), "names of obstacles configured under obstacle.<name>.*")
    occupied_threshold: int = param(50, "map cells with this occupancy or more are obstacles", low=1, high=100)
    ompl_time_limit_s: float = param(5.0, "OMPL planners: solve time [s] (wall; a loaded machine needs margin)",
                                     low=1e-3, high=600.0)
    base_planner: str = param("navigation_function", "base mode: navigation_function (map) or unicycle_rrt "
                              "(obstacles, motion primitives)", choices=BASE_PLANNERS)
    adjacency: int = param(2, "navigation function: 1 (side neighbours) or 2 (side and corner)", low=1, high=2)
    robot_radius: float = param(0.3, "unicycle_rrt: radius the obstacles are grown by [m]", low=0.0, high=100.0)
    primitive_speed: float = param(0.5, "unicycle_rrt: |v| of the primitives [m/s]", low=1e-6, high=100.0)
    primitive_turn_rate: float = param(1.0, "unicycle_rrt: |omega| of the turning primitives [rad/s]", low=0.0,
                                       high=100.0)
    primitive_duration_s: float = param(1.0, "unicycle_rrt: time each primitive is held [s]", low=1e-3, high=100.0)
    bounds: tuple[float, ...] = param((-5.0, 5.0, -5.0, 5.0), "unicycle_rrt: x_min, x_max, y_min, y_max [m]")
    goal_tolerance: float = param(0.2, "unicycle_rrt: distance to the goal that ends the search [m]", low=1e-6)
    frame_id: str = param("odom", "unicycle_rrt: frame of the plan (the mobile controller's odom frame)")
    start_gate: bool = param(False, "subscribe to joint_states only once a scripted plan is published, so a "
                             "simulator that expects this node (joint_states_subscriber) starts after it")


@dataclass(frozen=True)
class ObstacleParams:
    """One obstacle (``obstacle.<name>.*``, the simulator's fields: its section by y = 0 is used)."""

    shape: str = param("box", "box | sphere | cylinder (axis along world z)", choices=OBSTACLE_SHAPES)
    position: tuple[float, ...] = param((0.0, 0.0, 0.0), "centre xyz in the world [m]")
    size: tuple[float, ...] = param((0.1, 0.1, 0.1), "box full sizes xyz [m]", low=0.0)
    radius: float = param(0.05, "sphere / cylinder radius [m]", low=0.0)
    length: float = param(0.1, "cylinder length [m]", low=0.0)


@dataclass(frozen=True)
class GoalParams:
    """Scripted goal (``goal.*``)."""

    position: tuple[float, ...] = param((), "goal joint position [rad] (arm) or (x, y) [m] (base) (() = none)")


@dataclass(frozen=True)
class StartParams:
    """Start (``start.*``)."""

    position: tuple[float, ...] = param((), "start joint position [rad] / (x, y) or (x, y, theta) [m, rad] "
                                        "(() = joint_states / odom)")


PARAMETER_GROUPS: dict[str, type[Any]] = {
    "": MotionPlannerParams, "goal.": GoalParams, "start.": StartParams, "obstacle.<name>.": ObstacleParams,
}


class Refused(ValueError):
    """A goal that cannot be planned; the message says why."""


def section_of(name: str, o: ObstacleParams) -> Obstacle | None:
    """The obstacle's section by the arm's plane y = 0, in (x, z); None if it does not reach the plane.

    Raises:
        ValueError: wrong number of coordinates or sizes.
    """
    if len(o.position) != 3:
        raise ValueError(f"obstacle.{name}.position must have 3 values, got {list(o.position)}")
    x, y, z = (float(v) for v in o.position)
    if o.shape == "sphere":
        return Circle((x, z), math.sqrt(o.radius**2 - y**2)) if abs(y) < o.radius else None
    if o.shape == "cylinder":
        if abs(y) >= o.radius:
            return None
        return Polygon.box((x, z), (2.0 * math.sqrt(o.radius**2 - y**2), o.length))
    if len(o.size) != 3:
        raise ValueError(f"obstacle.{name}.size must have 3 values, got {list(o.size)}")
    return Polygon.box((x, z), (o.size[0], o.size[2])) if abs(y) < 0.5 * o.size[1] else None


def footprint_of(name: str, o: ObstacleParams) -> Obstacle:
    """The obstacle seen from above (world x-y), for a mobile base: disc for spheres and upright cylinders.

    Raises:
        ValueError: wrong number of coordinates or sizes.
    """
    if len(o.position) != 3:
        raise ValueError(f"obstacle.{name}.position must have 3 values, got {list(o.position)}")
    x, y = float(o.position[0]), float(o.position[1])
    if o.shape in ("sphere", "cylinder"):
        return Circle((x, y), o.radius)
    if len(o.size) != 3:
        raise ValueError(f"obstacle.{name}.size must have 3 values, got {list(o.size)}")
    return Polygon.box((x, y), (o.size[0], o.size[1]))


def grid_cells(msg: OccupancyGrid, threshold: int) -> np.ndarray:
    """Occupied cells of a map (rows = y, columns = x): bool (height, width); unknown (-1) counts as occupied."""
    w, h = int(msg.info.width), int(msg.info.height)
    data = np.asarray(msg.data, dtype=np.int64)
    if w == 0 or h == 0 or data.size != w * h:
        raise Refused(f"empty or malformed map ({w} x {h} cells, {data.size} values)")
    grid = data.reshape(h, w)
    return np.asarray((grid >= threshold) | (grid < 0), dtype=bool)


class MotionPlannerNode(Node):
    """The ``motion_planner`` node (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("motion_planner", **kwargs)
        self.p: MotionPlannerParams = rosutil.declare_params(self, MotionPlannerParams)
        self.gp: GoalParams = rosutil.declare_params(self, GoalParams, "goal.")
        self.sp: StartParams = rosutil.declare_params(self, StartParams, "start.")
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.throttle = rosutil.Throttle(2.0)
        self.n_published = 0
        self.n_refused = 0
        self.last_reason = ""
        self.map_msg: OccupancyGrid | None = None
        self.base_xy: np.ndarray | None = None
        try:
            self.param_obstacles: list[Obstacle] = []
            for name in self.p.obstacles:
                op: ObstacleParams = rosutil.declare_params(self, ObstacleParams, f"obstacle.{name}.")
                sec = section_of(name, op) if self.p.mode == "arm" else footprint_of(name, op)
                if sec is not None:
                    self.param_obstacles.append(sec)
            if self.p.mode == "arm":
                self.model = RobotModel.from_robot(self.p.robot)
                self.n = self.model.nv
                self.joint_names = list(self.model.joint_names)
                self.arm = PlanarArm.from_model(self.model, self.param_obstacles, self.p.clearance)
                vel = self._per_joint(self.p.velocity_limit, "velocity_limit")
                self.vmax: np.ndarray = np.asarray(self.model.velocity_limit, dtype=float) if vel is None else vel
                self.amax = self._per_joint(self.p.acceleration_limit, "acceleration_limit")
                if self.p.planner in OMPL_NAMES:
                    OMPLPlanner(self.arm, OMPL_NAMES[self.p.planner])  # ompl missing: refused at start-up
            else:
                self.n = 2
                b = self.p.bounds
                if len(b) != 4 or b[0] >= b[1] or b[2] >= b[3]:
                    raise ValueError(f"bounds must be x_min < x_max, y_min < y_max, got {list(self.p.bounds)}")
            for what, vals in (("start.position", self.sp.position), ("goal.position", self.gp.position)):
                ok = (self.n,) if self.p.mode == "arm" or what == "goal.position" else (2, 3)
                if vals and len(vals) not in ok:
                    raise ValueError(f"{what}: expected {' or '.join(map(str, ok))} values, got {len(vals)}")
        except OMPLUnavailable as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': planner {self.p.planner}: {exc}") from exc
        except (ValueError, TypeError) as exc:
            raise rosutil.ParameterError(f"node '{self.get_name()}': {exc}") from exc
        self.start: np.ndarray | None = np.asarray(self.sp.position, dtype=float) if self.sp.position else None
        self.prm: PRM | None = None
        self.diag = rosutil.Diagnostics(self, hardware_id=self.p.robot if self.p.mode == "arm" else "base")
        self.diag.update(mode=self.p.mode, planner=self.p.planner, obstacles=len(self.param_obstacles))
        self.plan_pub = self.create_publisher(Path, "plan", rosutil.LATCHED_QOS)
        self.create_subscription(OccupancyGrid, "map", self.on_map, rosutil.LATCHED_QOS)
        if self.p.mode == "arm":
            self.traj_pub = self.create_publisher(JointTrajectory, "joint_trajectory", rosutil.LATCHED_QOS)
            self.cpath_pub = self.create_publisher(JointTrajectory, "planner/cspace_path", rosutil.LATCHED_QOS)
            self.create_subscription(JointState, "planner/joint_goal", self.on_joint_goal, 10)
            if self.start is None:
                self.create_subscription(JointState, "joint_states", self.on_joint_states, rosutil.STATE_QOS)
        else:
            self.create_subscription(PoseStamped, "goal_pose", self.on_goal_pose, 10)
            if self.start is None:
                self.create_subscription(Odometry, "odom", self.on_odom, 10)
        self.scripted_pending = bool(self.gp.position)
        self.gated = False
        if self.scripted_pending and self.start is not None and self.p.mode == "arm":
            self._scripted()
        elif (self.scripted_pending and self.start is not None and self.p.mode == "base"
              and self.p.base_planner == "unicycle_rrt"):
            self._scripted_base()
        if not self.p.start_gate or not self.scripted_pending:
            self._open_gate()

    def _open_gate(self) -> None:
        """Subscribe to joint_states (content unused): a simulator expecting this node may start now."""
        if self.p.start_gate and not self.gated:
            self.gated = True
            self.create_subscription(JointState, "joint_states", lambda _msg: None, rosutil.STATE_QOS)

    # ------------------------------------------------------------------------- helpers
    def _per_joint(self, values: tuple[float, ...], name: str) -> np.ndarray | None:
        if not values:
            return None
        if len(values) == 1:
            return np.full(self.n, float(values[0]))
        if len(values) != self.n:
            raise ValueError(f"{name}: expected {self.n} values (or one for all joints), got {len(values)}")
        return np.asarray(values, dtype=float)

    def _refuse(self, source: str, reason: str) -> None:
        self.n_refused += 1
        self.last_reason = f"{source} refused: {reason}"
        if self.throttle(source):
            self.log.error(self.last_reason)
        self.diag.set("error", self.last_reason, 0.0, goals_refused=self.n_refused)

    def _order(self, names: list[str]) -> list[int]:
        if not names:
            return list(range(self.n))
        if sorted(names) != sorted(self.joint_names) or len(set(names)) != len(names):
            raise Refused(f"joint names {names} do not match the robot's {self.joint_names}")
        return [names.index(nm) for nm in self.joint_names]

    def _arm_now(self) -> PlanarArm:
        """The arm among the parameter obstacles and the map's occupied cells (cached until a new map)."""
        cached: PlanarArm | None = getattr(self, "_arm_cache", None)
        if cached is not None:
            return cached
        obs = list(self.param_obstacles)
        if self.map_msg is not None:
            occ = grid_cells(self.map_msg, self.p.occupied_threshold)
            res = float(self.map_msg.info.resolution)
            ox, oy = self.map_msg.info.origin.position.x, self.map_msg.info.origin.position.y
            for r, c in zip(*np.nonzero(occ)):
                obs.append(Polygon.box((ox + (c + 0.5) * res, oy + (r + 0.5) * res), (res, res)))
        self._arm_cache: PlanarArm | None = self.arm.with_obstacles(obs)
        return self._arm_cache

    # ------------------------------------------------------------------------- arm planning
    def plan_arm(self, q0: np.ndarray, q1: np.ndarray) -> tuple[TimingLaw, np.ndarray]:
        """Plan, shortcut and time a motion q0 -> q1; raises Refused with the reason."""
        for what, q in (("start", q0), ("goal", q1)):
            if q.shape != (self.n,) or not np.all(np.isfinite(q)):
                raise Refused(f"{what} must be {self.n} finite positions, got {q.tolist()}")
            lo, hi = self.model.lower_limit, self.model.upper_limit
            if np.any(q < lo) or np.any(q > hi):
                raise Refused(f"{what} {q.tolist()} is beyond the joint limits")
        arm = self._arm_now()
        if not arm.is_free(q0):
            raise Refused(f"the start {q0.tolist()} is inside an obstacle")
        if not arm.is_free(q1):
            raise Refused(f"the goal {q1.tolist()} is inside an obstacle")
        rng = np.random.default_rng(self.p.seed)
        res: PlanResult
        if self.p.planner in OMPL_NAMES:
            try:
                res = OMPLPlanner(arm, OMPL_NAMES[self.p.planner], self.p.ompl_time_limit_s,
                                  self.p.check_step).plan(q0, q1, rng)
            except OMPLUnavailable as exc:
                raise Refused(str(exc)) from exc
        elif self.p.planner == "prm":
            if self.prm is None or self.prm.arm is not arm:
                self.prm = PRM(arm, RoadmapParams(self.p.samples, self.p.max_neighbours, self.p.max_distance,
                                                  self.p.check_step)).build(rng)
            res = self.prm.query(q0, q1)
        else:
            tp = TreeParams(self.p.max_iterations, self.p.step_size, self.p.goal_bias, self.p.step_size,
                            self.p.check_step)
            res = (RRT(arm, tp) if self.p.planner == "rrt" else RRTConnect(arm, tp)).plan(q0, q1, rng)
        if res.path is None:
            raise Refused(f"no collision-free path ({self.p.planner}): {res.reason}")
        path = res.path
        if self.p.shortcut_attempts > 0:
            path = shortcut(arm, path, rng, self.p.shortcut_attempts, self.p.check_step)
        path[-1] = q1 + np.round((path[-1] - q1) / (2 * math.pi)) * 2 * math.pi  # exact goal angles
        if np.any(path < self.model.lower_limit) or np.any(path > self.model.upper_limit):
            raise Refused("the unwrapped path leaves the joint limits")
        if not arm.path_free(path, self.p.check_step):  # never publish an unchecked motion
            raise Refused("internal check: the path is not collision-free")
        try:
            law: TimingLaw
            if self.p.timing_law == "spline":
                if self.amax is None:
                    raise Refused("timing_law spline needs an acceleration_limit")
                law = timed_spline(arm, path, self.vmax, self.amax, self.p.check_step)
            else:
                law = PathTrajectory(path, self.p.timing_law, self.vmax, self.amax)
        except ValueError as exc:
            raise Refused(str(exc)) from exc
        return law, path

    def _publish_arm(self, law: TimingLaw, path: np.ndarray, start_time_s: float) -> None:
        samples = law.sample(dt=self.p.sample_period_s)
        plan = Plan(law, samples, None, law.duration, float("nan"))
        self.traj_pub.publish(joint_trajectory_msg(plan, self.joint_names, start_time_s))
        cp = JointTrajectory()
        cp.header.stamp = rosutil.s_to_stamp(start_time_s)
        cp.header.frame_id = "configuration"
        cp.joint_names = list(self.joint_names)
        cp.points = [JointTrajectoryPoint(positions=[float(v) for v in q]) for q in path]
        self.cpath_pub.publish(cp)
        msg = Path()
        msg.header.stamp = rosutil.s_to_stamp(start_time_s)
        msg.header.frame_id = "world"
        stride = max(1, samples.t.size // 500)
        for j in [*list(range(0, samples.t.size, stride)), samples.t.size - 1]:
            T = self.model.fk(samples.q[j])
            ps = PoseStamped()
            ps.header.frame_id = "world"
            ps.header.stamp = rosutil.s_to_stamp(start_time_s + float(samples.t[j]))
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in T[:3, 3])
            ps.pose.orientation.w = 1.0
            msg.poses.append(ps)
        self.plan_pub.publish(msg)
        self.start_after = samples.q[-1].copy()
        self.n_published += 1
        self.diag.set("ok", f"published a collision-free trajectory: {path.shape[0]} waypoints, {law.duration:.4g} s",
                      0.0, trajectories_published=self.n_published, waypoints=path.shape[0],
                      duration_s=f"{law.duration:.6g}")
        self.log.info(f"collision-free trajectory of {law.duration:.4g} s through {path.shape[0]} waypoints published")

    def _current(self) -> np.ndarray | None:
        after: np.ndarray | None = getattr(self, "start_after", None)
        return after if after is not None else self.start

    def _scripted(self) -> None:
        self.scripted_pending = False
        q0 = self._current()
        try:
            if q0 is None:
                raise Refused("no start position known")
            law, path = self.plan_arm(q0, np.asarray(self.gp.position, dtype=float))
        except Refused as exc:
            self._refuse("scripted goal", str(exc))
            return
        self._publish_arm(law, path, self.p.start_time_s)

    # ------------------------------------------------------------------------- callbacks
    def on_map(self, msg: OccupancyGrid) -> None:
        try:
            grid_cells(msg, self.p.occupied_threshold)
            if not (msg.info.resolution > 0.0 and math.isfinite(msg.info.resolution)):
                raise Refused(f"map resolution must be > 0, got {msg.info.resolution}")
        except Refused as exc:
            self.map_msg = None
            self._refuse("map", str(exc))
            return
        self.map_msg = msg
        self.prm = None
        self._arm_cache = None
        self.diag.update(map_cells=f"{msg.info.width}x{msg.info.height}")
        if (self.scripted_pending and self.p.mode == "base" and self.p.base_planner == "navigation_function"
                and (self.start is not None or self.base_xy is not None)):
            self._scripted_base()

    def on_joint_states(self, msg: JointState) -> None:
        try:
            idx = self._order(list(msg.name))
            q = np.asarray(msg.position, dtype=float)
            if q.size != self.n or not np.all(np.isfinite(q)):
                raise Refused("joint state with the wrong size or non-finite positions")
        except Refused as exc:
            if self.throttle("joint_states"):
                self.log.error(f"joint_states ignored: {exc}")
            return
        self.start_after = q[idx]
        if self.scripted_pending:
            self._scripted()

    def on_joint_goal(self, msg: JointState) -> None:
        try:
            idx = self._order(list(msg.name))
            pos = np.asarray(msg.position, dtype=float)
            if pos.size != self.n:
                raise Refused(f"expected {self.n} positions, got {pos.size}")
            q0 = self._current()
            if q0 is None:
                raise Refused("no start position known (give start.position or publish joint_states)")
            law, path = self.plan_arm(q0, pos[idx])
        except Refused as exc:
            self._refuse("joint goal", str(exc))
            return
        self._publish_arm(law, path, rosutil.stamp_to_s(msg.header.stamp))

    def on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        x, y, th = planar_pose(msg.pose.pose)
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(th):
            self.base_xy = np.array([p.x, p.y])
            self.base_pose = np.array([x, y, th])
            if self.scripted_pending and self.start is None and (
                    self.p.base_planner == "unicycle_rrt" or self.map_msg is not None):
                self._scripted_base()

    def _scripted_base(self) -> None:
        self.scripted_pending = False
        goal = PoseStamped()
        goal.header.stamp = rosutil.s_to_stamp(self.p.start_time_s)
        goal.pose.position.x, goal.pose.position.y = (float(v) for v in self.gp.position[:2])
        goal.pose.orientation.w = 1.0
        self.on_goal_pose(goal, "scripted goal")
        if self.p.start_gate:
            self._open_gate()

    def plan_unicycle(self, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Timed postures (t from 0, (m, 3)) from start (x, y, theta) to within goal_tolerance of goal.

        Raises:
            Refused: non-finite input or no path within the budget.
        """
        if start.size != 3 or not np.all(np.isfinite(start)) or not np.all(np.isfinite(goal)):
            raise Refused(f"unicycle_rrt needs a finite start (x, y, theta) and goal (x, y), got "
                          f"{start.tolist()} and {goal.tolist()}")
        v, w = self.p.primitive_speed, self.p.primitive_turn_rate
        rrt = UnicycleRRT(self.param_obstacles, self.p.bounds, self.p.robot_radius,
                          [(v, 0.0), (v, w), (v, -w), (-v, 0.0), (-v, w), (-v, -w)], self.p.primitive_duration_s,
                          check_step=self.p.check_step)  # [m] here: every primitive checked every <= 1 cm
        res = rrt.plan(start, goal, np.random.default_rng(self.p.seed), self.p.max_iterations,
                       self.p.goal_tolerance, self.p.goal_bias)
        if not res.success:
            raise Refused(f"no collision-free unicycle path: {res.reason}")
        return timed_unicycle(res, self.p.sample_period_s)

    def on_goal_pose(self, msg: PoseStamped, source: str = "goal pose") -> None:
        if self.p.base_planner == "unicycle_rrt":
            self._on_goal_unicycle(msg, source)
            return
        try:
            if self.map_msg is None:
                raise Refused("no map received on 'map'")
            goal = np.array([msg.pose.position.x, msg.pose.position.y])
            start = self.start[:2] if self.start is not None else self.base_xy
            if start is None:
                raise Refused("no start position known (give start.position or publish odom)")
            cells = self.plan_base(start, goal)
        except Refused as exc:
            self._refuse(source, str(exc))
            return
        info = self.map_msg.info
        path = Path()
        path.header.stamp = msg.header.stamp
        path.header.frame_id = self.map_msg.header.frame_id or "map"
        for r, c in cells:
            ps = PoseStamped()
            ps.header = path.header
            ps.pose.position.x = info.origin.position.x + (c + 0.5) * info.resolution
            ps.pose.position.y = info.origin.position.y + (r + 0.5) * info.resolution
            ps.pose.orientation.w = 1.0
            path.poses.append(ps)
        self.plan_pub.publish(path)
        self.n_published += 1
        self.diag.set("ok", f"published a grid path of {len(cells)} cells", 0.0, plans_published=self.n_published)

    def _on_goal_unicycle(self, msg: PoseStamped, source: str) -> None:
        try:
            goal = np.array([msg.pose.position.x, msg.pose.position.y])
            start = self.start if self.start is not None else getattr(self, "base_pose", None)
            if start is None:
                raise Refused("no start posture known (give start.position or publish odom)")
            if start.size == 2:
                start = np.array([start[0], start[1], 0.0])
            t, q = self.plan_unicycle(start, goal)
        except Refused as exc:
            self._refuse(source, str(exc))
            return
        t0 = rosutil.stamp_to_s(msg.header.stamp)
        path = Path()
        path.header.stamp = msg.header.stamp
        path.header.frame_id = self.p.frame_id
        for tj, qj in zip(t, q):
            ps = PoseStamped()
            ps.header.frame_id = self.p.frame_id
            ps.header.stamp = rosutil.s_to_stamp(t0 + float(tj))
            set_planar_pose(ps.pose, float(qj[0]), float(qj[1]), float(qj[2]))
            path.poses.append(ps)
        self.plan_pub.publish(path)
        self.n_published += 1
        self.diag.set("ok", f"published a unicycle path of {t[-1]:.4g} s ({q.shape[0]} poses)", 0.0,
                      plans_published=self.n_published)
        self.log.info(f"unicycle path of {t[-1]:.4g} s published")

    def plan_base(self, start: np.ndarray, goal: np.ndarray) -> list[tuple[int, int]]:
        """Cells from start to goal (navigation function, 2-adjacency); raises Refused."""
        assert self.map_msg is not None
        occ = grid_cells(self.map_msg, self.p.occupied_threshold)
        info = self.map_msg.info
        if not np.all(np.isfinite(goal)):
            raise Refused(f"goal must be finite, got {goal.tolist()}")

        def cell(p: np.ndarray, what: str) -> tuple[int, int]:
            c = math.floor((p[0] - info.origin.position.x) / info.resolution)
            r = math.floor((p[1] - info.origin.position.y) / info.resolution)
            if not (0 <= r < occ.shape[0] and 0 <= c < occ.shape[1]):
                raise Refused(f"{what} {p.tolist()} is outside the map")
            if occ[r, c]:
                raise Refused(f"{what} {p.tolist()} is inside an obstacle")
            return r, c

        s, g = cell(start, "start"), cell(goal, "goal")
        val = navigation_function(occ, g, self.p.adjacency)
        if val[s] == UNREACHED:
            raise Refused("the goal is not reachable from the start on this map")
        return descend_grid(val, s, self.p.adjacency)


def main(argv: list[str] | None = None) -> int:
    """Run the ``motion_planner`` node (exit 2 on invalid parameters)."""
    return rosutil.run_node(lambda: MotionPlannerNode(), argv)


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
