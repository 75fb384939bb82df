"""The controller node in-process: lockstep answers, reference topic, bad input, saturation, trajectories.

A private rclpy context with the controller and a small "fake sim" node spinning in an executor
thread; every wait is bounded. ROS_DOMAIN_ID 30 or 31, one per pytest-xdist worker (control range
30-34), localhost discovery.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rc2_control.model import RobotModel
from rc2_control.nodes.controller_node import ControllerNode
from rc2_core import rosutil
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(30, 2, override="RC2_TEST_DOMAIN_CONTROL")  # one per pytest-xdist worker
use_domain(DOMAIN)

WAIT_S = 10.0  # generous bound for discovery + one reply on a loaded 2-core machine
G_TOL = 1e-9  # the node publishes float64 torques computed by the same model: exact up to rounding
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S)


class FakeSim(Node):
    """Publishes states on demand, collects /joint_commands and controller/reference."""

    def __init__(self, context: Context) -> None:
        super().__init__("fake_sim", context=context)
        self.pub = self.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        self.traj_pub = self.create_publisher(JointTrajectory, "/joint_trajectory", rosutil.LATCHED_QOS)
        self.coll_pub = self.create_publisher(Bool, "/collision/detected", rosutil.LATCHED_QOS)
        self.res_pub = self.create_publisher(JointState, "/collision/residual", rosutil.STATE_QOS)
        self.cmds: list[JointState] = []
        self.refs: list[JointState] = []
        self.create_subscription(JointState, "/joint_commands", self.cmds.append, rosutil.STATE_QOS)
        self.create_subscription(JointState, "controller/reference", self.refs.append, rosutil.STATE_QOS)

    def send(self, t: float, q, qd, names=JOINTS) -> None:
        msg = JointState()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.name = list(names)
        msg.position = [float(v) for v in q]
        msg.velocity = [float(v) for v in qd]
        msg.effort = [0.0] * len(q)
        self.pub.publish(msg)

    def answer(self, t: float, q, qd, names=JOINTS, timeout: float = WAIT_S) -> JointState | None:
        """Send a state and wait for the command with the same stamp (lockstep)."""
        want = rosutil.stamp_ns(rosutil.s_to_stamp(t))
        self.send(t, q, qd, names)
        ok = wait_for(lambda: any(rosutil.stamp_ns(c.header.stamp) == want for c in self.cmds), timeout)
        if not ok:
            return None
        return next(c for c in self.cmds if rosutil.stamp_ns(c.header.stamp) == want)


class Harness(PrivateRos):
    def __init__(self, params: dict) -> None:
        super().__init__(DOMAIN)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.ctrl = self.add(ControllerNode(context=self.context, parameter_overrides=overrides))
        self.sim = self.add(FakeSim(self.context))
        self.start()
        assert wait_for(lambda: self.sim.pub.get_subscription_count() >= 1
                        and self.sim.count_subscribers("/joint_commands") >= 1
                        and self.ctrl.cmd_pub.get_subscription_count() >= 1), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[[dict], Harness]]:
    yield from closing_factory(Harness)


def test_gravity_compensation_answers_each_state_with_same_stamp(harness) -> None:
    h = harness({"robot": "planar_2r", "law": "gravity_compensation"})
    model = RobotModel.from_robot("planar_2r")
    for k, q in enumerate(([0.0, 0.0], [0.3, -0.5], [1.0, 2.0])):
        cmd = h.sim.answer(k * 1e-3, q, [0.0, 0.0])
        assert cmd is not None, f"no command for state {k}"
        assert list(cmd.name) == JOINTS
        np.testing.assert_allclose(cmd.effort, model.gravity(np.array(q)), atol=G_TOL)
    assert wait_for(lambda: len(h.sim.refs) >= 3)
    np.testing.assert_allclose(h.sim.refs[-1].effort, model.gravity(np.array([1.0, 2.0])), atol=G_TOL)


def test_state_with_permuted_names_is_reordered(harness) -> None:
    h = harness({"law": "gravity_compensation"})
    model = RobotModel.from_robot("planar_2r")
    cmd = h.sim.answer(0.0, [2.0, 1.0], [0.0, 0.0], names=["joint2", "joint1"])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, model.gravity(np.array([1.0, 2.0])), atol=G_TOL)


def test_bad_states_are_rejected_and_node_survives(harness) -> None:
    h = harness({"law": "pd_gravity"})
    REJECT_WAIT_S = 0.5  # a reply would arrive in milliseconds; half a second proves there was none
    h.sim.send(0.001, [float("nan"), 0.0], [0.0, 0.0])
    h.sim.send(0.002, [0.0], [0.0])
    h.sim.send(0.003, [0.0, 0.0], [0.0, 0.0], names=["joint1", "elbow"])
    assert not wait_for(lambda: len(h.sim.cmds) > 0, REJECT_WAIT_S)
    assert h.ctrl.n_rejected == 3
    assert h.sim.answer(0.004, [0.0, 0.0], [0.0, 0.0]) is not None


def test_torque_saturation_clamps_to_effort_limit(harness) -> None:
    h = harness({"law": "pd", "gains.kp": [1e4], "gains.kd": [0.0], "setpoint.position": [3.0, -3.0]})
    cmd = h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0])
    assert cmd is not None
    limit = RobotModel.from_robot("planar_2r").effort_limit
    np.testing.assert_allclose(cmd.effort, [limit[0], -limit[1]], atol=G_TOL)
    assert h.ctrl.n_clamped_steps == 1
    assert h.ctrl.diag.values.get("clamped_steps") == "1"


def test_bad_parameters_refuse_to_start() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        for params, text in (({"law": "no_such_law"}, "no_such_law"),
                             ({"law": "pd", "gains.kp": [1.0, 2.0, 3.0]}, "kp"),
                             ({"setpoint.position": [1.0]}, "setpoint.position"),
                             ({"reaction": "explode"}, "reaction"),
                             ({"accommodation_source": "oracle"}, "accommodation_source"),
                             ({"accommodation_source": "detector"}, "accommodate")):  # the law has no accommodate
            with pytest.raises(ValueError, match=text):
                ControllerNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    finally:
        rclpy.try_shutdown(context=context)


def _traj(points, names=JOINTS) -> JointTrajectory:
    msg = JointTrajectory()
    msg.joint_names = list(names)
    for t, pos, vel in points:
        pt = JointTrajectoryPoint()
        pt.positions = list(pos)
        pt.velocities = list(vel)
        pt.time_from_start.sec = int(t)
        pt.time_from_start.nanosec = round((t - int(t)) * 1e9)
        msg.points.append(pt)
    return msg


def test_wait_for_trajectory_then_follow_and_hold_last_point(harness) -> None:
    h = harness({"law": "pd_gravity", "wait_for_trajectory": True})
    NO_REPLY_S = 0.5  # see test_bad_states...
    h.sim.send(0.0, [0.0, 0.0], [0.0, 0.0])
    assert not wait_for(lambda: len(h.sim.cmds) > 0, NO_REPLY_S), "answered before any trajectory"
    h.sim.traj_pub.publish(_traj([(1.0, [1.0, 0.5], [0.0, 0.0])]))
    # the waiting state (t = 0) is answered as soon as the trajectory arrives; the trajectory starts there
    assert wait_for(lambda: any(rosutil.stamp_ns(c.header.stamp) == 0 for c in h.sim.cmds)), "state 0 unanswered"
    assert h.sim.answer(0.5, [0.0, 0.0], [0.0, 0.0]) is not None
    assert h.sim.answer(5.0, [0.0, 0.0], [0.0, 0.0]) is not None
    assert wait_for(lambda: len(h.sim.refs) >= 3)
    mid, end = h.sim.refs[-2], h.sim.refs[-1]
    CUBIC_MID_TOL = 1e-9  # cubic Hermite from rest to rest is exactly half-way at half time
    np.testing.assert_allclose(mid.position, [0.5, 0.25], atol=CUBIC_MID_TOL)
    np.testing.assert_allclose(end.position, [1.0, 0.5], atol=CUBIC_MID_TOL)
    np.testing.assert_allclose(end.velocity, [0.0, 0.0], atol=CUBIC_MID_TOL)


def test_set_point_releases_a_controller_waiting_for_a_trajectory(harness) -> None:
    """A set-point is a reference too: a controller that waits for trajectories answers at once (no freeze)."""
    h = harness({"law": "pd_gravity", "wait_for_trajectory": True})
    NO_REPLY_S = 0.5  # see test_bad_states...
    h.sim.send(0.0, [0.0, 0.0], [0.0, 0.0])
    assert not wait_for(lambda: len(h.sim.cmds) > 0, NO_REPLY_S), "answered before any reference"
    sp_pub = h.sim.create_publisher(JointState, "controller/setpoint", 10)
    assert wait_for(lambda: sp_pub.get_subscription_count() >= 1)
    sp = JointState()
    sp.name, sp.position = JOINTS, [0.4, -0.2]
    sp_pub.publish(sp)
    assert wait_for(lambda: any(rosutil.stamp_ns(c.header.stamp) == 0 for c in h.sim.cmds)), "state 0 unanswered"
    assert wait_for(lambda: len(h.sim.refs) >= 1)
    np.testing.assert_allclose(h.sim.refs[-1].position, [0.4, -0.2], atol=0.0)
    # and a trajectory may follow the set-point at any time
    h.sim.traj_pub.publish(_traj([(1.0, [1.0, 0.5], [0.0, 0.0])]))
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    assert h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0]) is not None
    assert h.ctrl.traj is not None


def test_repeated_state_gets_the_same_answer_and_integrates_once(harness) -> None:
    """The simulator republishes an unanswered state; the PID's integral must not see it twice.

    Oracle: the same law stepped once per state, outside ROS.
    """
    from rc2_control.laws import LAWS, Reference, make_law

    gains = {"kp": (10.0,), "kd": (1.0,), "ki": (50.0,)}
    h = harness({"law": "pid", **{f"gains.{k}": list(v) for k, v in gains.items()}, "setpoint.position": [1.0, 1.0]})
    law = make_law("pid", RobotModel.from_robot("planar_2r"), LAWS["pid"].Gains(**gains))
    ref = Reference(2)
    ref.set_joint(np.array([1.0, 1.0]))
    for k in range(5):
        b = h.sim.answer(k * 1e-3, [0.0, 0.0], [0.0, 0.0])
        assert b is not None
        want = law.step(k * 1e-3, np.zeros(2), np.zeros(2), ref)
        np.testing.assert_allclose(b.effort, want, rtol=0, atol=G_TOL)
        n = len(h.sim.cmds)
        h.sim.send(k * 1e-3, [0.0, 0.0], [0.0, 0.0])  # asked again
        assert wait_for(lambda n=n: len(h.sim.cmds) == n + 1)
        again = h.sim.cmds[-1]
        assert again.header.stamp == b.header.stamp and list(again.effort) == list(b.effort)
    assert h.ctrl.n_answered == 5


def test_bad_trajectory_is_rejected_with_clear_reason(harness) -> None:
    h = harness({"law": "pd_gravity"})
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    h.sim.traj_pub.publish(_traj([(1.0, [1.0, 0.5], []), (0.5, [0.0, 0.0], [])]))
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    assert h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0]) is not None
    assert h.ctrl.traj is None
    assert "increase strictly" in h.ctrl.diag.values["last_rejected"]


def test_path_tolerance_violation_aborts_to_hold(harness) -> None:
    h = harness({"law": "pd_gravity", "path_tolerance": [0.1]})
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    h.sim.traj_pub.publish(_traj([(1.0, [1.0, 0.0], [0.0, 0.0])]))
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    assert h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0]) is not None
    assert h.ctrl.state == "running"
    assert h.sim.answer(0.6, [0.0, 0.0], [0.0, 0.0]) is not None  # reference ~0.65 rad ahead of q: violated
    assert h.ctrl.state == "aborted"
    assert h.ctrl.traj is None
    np.testing.assert_allclose(h.ctrl.ref.q, [0.0, 0.0])


def test_collision_float_reaction_switches_to_gravity_compensation(harness) -> None:
    h = harness({"law": "pd", "reaction": "float", "setpoint.position": [1.0, 1.0]})
    model = RobotModel.from_robot("planar_2r")
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    h.sim.coll_pub.publish(Bool(data=True))
    assert wait_for(lambda: h.ctrl.state == "reacting")
    cmd = h.sim.answer(0.001, [0.2, 0.1], [0.0, 0.0])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, model.gravity(np.array([0.2, 0.1])), atol=G_TOL)


ISSUE_LAWS = ("gravity_compensation", "pd", "pd_gravity_setpoint", "pd_gravity_approx", "pd_gravity", "pid",
              "pid_saturated", "ilc_gravity", "feedforward_pd", "feedforward_variable_pd", "computed_torque",
              "computed_torque_pid", "passivity", "robust", "adaptive", "cartesian_pd", "cartesian_pd_variant",
              "cartesian_fl")
CARTESIAN = ("cartesian_pd", "cartesian_pd_variant", "cartesian_fl")


@pytest.mark.parametrize("law", ISSUE_LAWS)
def test_each_law_rejects_bad_references_and_saturates(harness, law) -> None:
    """Per law (issue 4): NaN / wrong-size set-points and trajectories are rejected, the command stays
    finite; a believed model 100x heavier (or Kp = 1e4) asks for more than the effort limit: clamped."""
    params = {"law": law, "model.mass_scale": [100], "setpoint.position": [1.0, 0.5]}
    if law in ("pd", "pid", "pid_saturated", "ilc_gravity"):  # model-free: saturate through the gain
        params["gains.kp"] = [1e4]
    h = harness(params)
    from geometry_msgs.msg import PoseStamped

    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    bad = JointState(name=JOINTS, position=[float("nan"), 0.0])
    short = JointState(name=JOINTS[:1], position=[0.0])
    setpoint_pub = h.sim.create_publisher(JointState, "controller/setpoint", 10)
    pose_pub = h.sim.create_publisher(PoseStamped, "controller/pose_setpoint", 10)
    assert wait_for(lambda: setpoint_pub.get_subscription_count() >= 1 and pose_pub.get_subscription_count() >= 1)
    before = h.ctrl.n_rejected
    setpoint_pub.publish(bad)
    setpoint_pub.publish(short)
    pose = PoseStamped()
    pose.pose.position.x = float("nan")
    pose_pub.publish(pose)
    h.sim.traj_pub.publish(_traj([(1.0, [1.0], [])]))  # one value for two joints
    assert wait_for(lambda: h.ctrl.n_rejected >= before + 3)
    # the trajectory is checked at the next state: it must have arrived before that state is sent
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    cmd = h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0])
    assert cmd is not None
    assert wait_for(lambda: h.ctrl.n_rejected >= before + 4)  # the trajectory is checked at the next state
    assert np.isfinite(cmd.effort).all()
    limit = RobotModel.from_robot("planar_2r").effort_limit
    # Replay the law the node built (same believed model, gains, friction, reference, states and stamps) to get
    # its unclamped command: the node must send exactly that, clipped joint by joint to the URDF limits.
    from rc2_control.laws import Reference, make_law

    replay = make_law(law, h.ctrl.model, h.ctrl.gains)
    replay.set_friction(h.ctrl.law.fv)
    ref = Reference.hold(h.ctrl.ref.q)
    if h.ctrl.ref.x is not None:
        ref.x = h.ctrl.ref.x.copy()
    zero = np.zeros(2)
    replay.step(0.0, zero, zero, ref)
    raw = replay.step(0.001, zero, zero, ref).copy()
    assert np.abs(raw).max() > limit.max()  # the law asks for more than the actuators can give
    np.testing.assert_allclose(cmd.effort, np.clip(raw, -limit, limit), atol=G_TOL)
    assert h.ctrl.n_clamped_steps == 2  # both answered states were clamped, and counted
    if law not in CARTESIAN:
        np.testing.assert_allclose(h.ctrl.ref.q, [1.0, 0.5])  # the valid set-point survived


def test_integer_gain_overrides_are_accepted_as_floats(harness) -> None:
    h = harness({"law": "pd", "gains.kp": [100, 50], "gains.kd": [0, 0], "setpoint.position": [1.0, 1.0]})
    cmd = h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, [100.0, 50.0], atol=G_TOL)


def test_cartesian_law_publishes_ee_pose_and_uses_pose_setpoint(harness) -> None:
    from geometry_msgs.msg import PoseStamped

    h = harness({"law": "cartesian_pd", "setpoint.pose": [0.9, 0.0, 0.8]})
    poses: list[PoseStamped] = []
    h.sim.create_subscription(PoseStamped, "controller/ee_pose", poses.append, 10)
    assert wait_for(lambda: h.ctrl.pose_pub.get_subscription_count() >= 1)
    q = np.array([0.3, 0.6])
    assert h.sim.answer(0.0, q, [0.0, 0.0]) is not None
    assert wait_for(lambda: len(poses) >= 1)
    p = RobotModel.from_robot("planar_2r").fk(q)[:3, 3]
    np.testing.assert_allclose([poses[0].pose.position.x, poses[0].pose.position.y, poses[0].pose.position.z], p,
                               atol=G_TOL)
    np.testing.assert_allclose(h.ctrl.ref.x, [0.9, 0.0, 0.8])


def test_adaptive_law_publishes_its_estimate(harness) -> None:
    from std_msgs.msg import Float64MultiArray

    h = harness({"law": "adaptive", "gains.initial_payload": 0.25})
    est: list[Float64MultiArray] = []
    h.sim.create_subscription(Float64MultiArray, "controller/estimate", est.append, rosutil.STATE_QOS)
    assert wait_for(lambda: h.ctrl.estimate_pub.get_subscription_count() >= 1)
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    assert wait_for(lambda: len(est) >= 1)
    assert list(est[0].data) == [0.25]


def test_reflex_reaction_pushes_along_the_residual(harness) -> None:
    h = harness({"law": "pd_gravity", "reaction": "reflex", "reflex_gain": 2.0, "hold_kd": [0.0]})
    model = RobotModel.from_robot("planar_2r")
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    h.sim.res_pub.publish(JointState(name=JOINTS, effort=[3.0, -1.0]))
    assert wait_for(lambda: np.array_equal(h.ctrl.residual, [3.0, -1.0]))
    h.sim.coll_pub.publish(Bool(data=True))
    assert wait_for(lambda: h.ctrl.state == "reacting")
    cmd = h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, model.gravity(np.zeros(2)) + 2.0 * np.array([3.0, -1.0]), atol=G_TOL)


def test_goal_tolerance_violation_after_goal_time_aborts(harness) -> None:
    h = harness({"law": "pd_gravity", "goal_tolerance": [0.01], "goal_time_tolerance_s": 0.5})
    assert h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0]) is not None
    h.sim.traj_pub.publish(_traj([(0.2, [0.1, 0.0], [0.0, 0.0])]))
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    assert h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0]) is not None
    assert h.sim.answer(0.6, [0.0, 0.0], [0.0, 0.0]) is not None  # within goal time: not judged yet
    assert h.ctrl.state == "running"
    assert h.sim.answer(0.8, [0.0, 0.0], [0.0, 0.0]) is not None  # 0.8 > 0.201 + 0.5, |e| = 0.1 > 0.01
    assert h.ctrl.state == "aborted"
    assert "goal tolerance violated on joint1" in h.ctrl.diag.message


def test_hold_reaction_holds_where_the_collision_was_detected(harness) -> None:
    h = harness({"law": "pd_gravity", "reaction": "hold", "setpoint.position": [1.0, 1.0]})
    assert h.sim.answer(0.0, [0.2, 0.3], [0.0, 0.0]) is not None
    h.sim.coll_pub.publish(Bool(data=True))
    assert wait_for(lambda: h.ctrl.state == "reacting")
    np.testing.assert_allclose(h.ctrl.ref.q, [0.2, 0.3])
    model = RobotModel.from_robot("planar_2r")
    cmd = h.sim.answer(0.001, [0.2, 0.3], [0.0, 0.0])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, model.gravity(np.array([0.2, 0.3])), atol=G_TOL)


def test_velocity_law_fills_the_velocity_field(harness) -> None:
    from rc2_control.laws import LAWS

    velocity_laws = sorted(n for n, c in LAWS.items() if c.command_mode == "velocity")
    if not velocity_laws:
        pytest.skip("no velocity-output law registered")
    h = harness({"law": velocity_laws[0], "setpoint.position": [0.5, 0.5]})
    cmd = h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0])
    assert cmd is not None
    assert len(cmd.velocity) == 2 and len(cmd.effort) == 0
    assert np.isfinite(cmd.velocity).all()


def test_believed_payload_enters_the_model(harness) -> None:
    h = harness({"law": "gravity_compensation", "model.payload_mass": 0.5, "model.mass_scale": [1.0, 0.9]})
    believed = RobotModel.from_robot("planar_2r").with_mass_scale([1.0, 0.9]).with_payload(0.5)
    q = np.array([0.4, -0.2])
    cmd = h.sim.answer(0.0, q, [0.0, 0.0])
    assert cmd is not None
    np.testing.assert_allclose(cmd.effort, believed.gravity(q), atol=G_TOL)


def test_cartesian_trajectory_is_interpolated_from_the_current_tip(harness) -> None:
    from geometry_msgs.msg import Transform
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

    h = harness({"law": "cartesian_fl"})
    model = RobotModel.from_robot("planar_2r")
    q = np.array([0.3, 0.6])
    assert h.sim.answer(0.0, q, [0.0, 0.0]) is not None
    x0 = model.fk(q)[:3, 3]
    pub = h.sim.create_publisher(MultiDOFJointTrajectory, "/cartesian_trajectory", rosutil.LATCHED_QOS)
    msg = MultiDOFJointTrajectory()
    msg.joint_names = ["tip"]
    tr = Transform()
    tr.translation.x, tr.translation.y, tr.translation.z = 0.9, 0.0, 0.8
    pt = MultiDOFJointTrajectoryPoint(transforms=[tr])
    pt.time_from_start.sec = 1
    msg.points = [pt]
    pub.publish(msg)
    assert wait_for(lambda: h.ctrl.traj_pending is not None)
    assert h.sim.answer(0.001, q, [0.0, 0.0]) is not None  # starts here, from the current tip position
    assert h.sim.answer(0.501, q, [0.0, 0.0]) is not None
    LINEAR_TOL = 1e-9  # positions only: linear interpolation, half-way at half time
    np.testing.assert_allclose(h.ctrl.ref.x, (x0 + np.array([0.9, 0.0, 0.8])) / 2, atol=LINEAR_TOL)
    assert h.sim.answer(2.0, q, [0.0, 0.0]) is not None
    np.testing.assert_allclose(h.ctrl.ref.x, [0.9, 0.0, 0.8], atol=LINEAR_TOL)
    np.testing.assert_allclose(h.ctrl.ref.xd, 0.0, atol=LINEAR_TOL)


def test_believed_viscous_friction_reaches_the_law(harness) -> None:
    """model.viscous_friction -> Law.set_friction: computed torque (002 eq. (87)) adds F̂v qd to its command."""
    fv = np.array([0.3, 0.2])
    kd = 5.0
    h = harness({"law": "computed_torque", "gains.kp": [100.0], "gains.kd": [kd], "model.viscous_friction": fv.tolist(),
                 "setpoint.position": [0.4, -0.2]})
    np.testing.assert_array_equal(h.ctrl.law.fv, fv)
    model = RobotModel.from_robot("planar_2r")
    q, qd = np.array([0.4, -0.2]), np.array([0.5, -0.4])
    cmd = h.sim.answer(0.0, q, qd)
    assert cmd is not None
    without = model.inverse_dynamics(q, qd, kd * (0.0 - qd))  # e = 0, set-point: a = -Kd qd
    np.testing.assert_allclose(cmd.effort, without + fv * qd, atol=G_TOL)
    assert np.abs(fv * qd).min() > 1e6 * G_TOL  # the friction term is far above the comparison tolerance


def test_wrong_size_believed_friction_refuses_to_start() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ValueError, match="viscous_friction"):
            ControllerNode(context=context, parameter_overrides=[
                Parameter("model.viscous_friction", value=[0.1, 0.2, 0.3])])
    finally:
        rclpy.try_shutdown(context=context)


def test_gains_change_at_run_time_after_validation(harness) -> None:
    """gains.* are applied on change (the next command follows the new law); invalid ones are refused."""
    h = harness({"law": "pd", "gains.kp": [10.0], "gains.kd": [0.0], "setpoint.position": [1.0, 1.0]})
    a = h.sim.answer(0.0, [0.0, 0.0], [0.0, 0.0])
    assert a is not None
    np.testing.assert_allclose(a.effort, [10.0, 10.0], atol=G_TOL)
    bad = h.ctrl.set_parameters([Parameter("gains.kp", value=[1.0, 2.0, 3.0])])[0]
    assert not bad.successful and "kp" in bad.reason
    assert h.ctrl.set_parameters([Parameter("gains.kp", value=[30.0, 40.0])])[0].successful
    b = h.sim.answer(0.001, [0.0, 0.0], [0.0, 0.0])
    assert b is not None
    np.testing.assert_allclose(b.effort, [30.0, 40.0], atol=G_TOL)
    assert not h.ctrl.set_parameters([Parameter("law", value="pid")])[0].successful  # read-only
    assert h.ctrl.set_parameters([Parameter("setpoint.position", value=[0.5, 0.5])])[0].successful
    c = h.sim.answer(0.002, [0.0, 0.0], [0.0, 0.0])
    assert c is not None
    np.testing.assert_allclose(c.effort, [15.0, 20.0], atol=G_TOL)


def test_gains_not_given_are_derived_from_the_inertia_at_the_first_state(harness) -> None:
    """pd_gravity without gains.*: Kp_i = ω² M̂_ii(q0), Kd_i = 2ζω M̂_ii(q0) at the first state (ω = 20, ζ = 1)."""
    from rc2_control.gains import derive_gains

    model = RobotModel.from_robot("planar_2r")
    q0, qd0, qs = np.array([0.3, -0.5]), np.array([0.1, -0.2]), np.array([0.4, -0.3])
    h = harness({"law": "pd_gravity", "setpoint.position": qs.tolist(), "control_rate_hz": 1000.0})
    a = h.sim.answer(0.0, q0, qd0)
    assert a is not None
    g = derive_gains("pd_gravity", model, q0, 1e-3)
    m = np.diag(model.inertia(q0))
    np.testing.assert_allclose(g.kp, 400.0 * m, rtol=1e-12)  # the formula itself
    np.testing.assert_allclose(g.kd, 40.0 * m, rtol=1e-12)
    expected = np.asarray(g.kp) * (qs - q0) - np.asarray(g.kd) * qd0 + model.gravity(q0)
    np.testing.assert_allclose(a.effort, expected, atol=G_TOL)
    # a given field is kept, the others still derived. The first controller is closed first: it listens on the
    # same topics and would answer the second harness's state with its own gains.
    h.close()
    h2 = harness({"law": "pd_gravity", "setpoint.position": qs.tolist(), "gains.kp": [50.0]})
    b = h2.sim.answer(0.0, q0, qd0)
    assert b is not None
    np.testing.assert_allclose(b.effort, 50.0 * (qs - q0) - np.asarray(g.kd) * qd0 + model.gravity(q0), atol=G_TOL)


def test_gains_unstable_at_the_control_rate_refuse_to_start() -> None:
    """iiwa7 with the uniform defaults (Kd = 20 on a wrist of M_77 ~ 1e-3 kg m²) at 1 kHz: refused, with the reason."""
    context = Context()
    rclpy.init(context=context)
    q0 = [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    try:
        for params in ({"robot": "iiwa7", "law": "pd_gravity", "default_gains": "uniform", "gains_q0": q0},
                       {"robot": "iiwa7", "law": "pid", "gains.kd": [20.0], "gains_q0": q0}):
            with pytest.raises(ValueError, match=r"UNSTABLE.*derived defaults would be"):
                ControllerNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        node = ControllerNode(context=context, parameter_overrides=[  # derived: accepted
            Parameter("robot", value="iiwa7"), Parameter("law", value="pid"), Parameter("gains_q0", value=q0)])
        assert np.asarray(node.gains.kd).size == 7
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_pose_setpoint_orientation_reaches_the_pose_laws(harness) -> None:
    """pose_pd on iiwa7: controller/pose_setpoint's orientation is the law's R_d (its command is the law's)."""
    from geometry_msgs.msg import PoseStamped

    from rc2_control import orientation as ori
    from rc2_control.laws import Reference, make_law

    iiwa = RobotModel.from_robot("iiwa7")
    names = list(iiwa.joint_names)
    q = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
    h = harness({"robot": "iiwa7", "law": "pose_pd", "gains_q0": q.tolist(), "clamp_effort": False})
    pub = h.sim.create_publisher(PoseStamped, "controller/pose_setpoint", 10)
    T0 = iiwa.fk(q)
    R_d = ori.rot_z3(0.1) @ T0[:3, :3]
    p_d = T0[:3, 3] + [0.01, 0.0, -0.01]
    msg = PoseStamped()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p_d)
    qx, qy, qz, qw = ori.quaternion_from_matrix(R_d)
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = qx, qy, qz, qw
    assert wait_for(lambda: pub.get_subscription_count() >= 1)
    pub.publish(msg)
    assert wait_for(lambda: h.ctrl.ref.rot is not None)
    a = h.sim.answer(0.0, q, np.zeros(7), names=names)
    assert a is not None
    ref = Reference(7)
    ref.x, ref.rot = p_d, R_d
    expected = make_law("pose_pd", iiwa, h.ctrl.gains).step(0.0, q, np.zeros(7), ref)
    np.testing.assert_allclose(a.effort, expected, atol=1e-9)
    assert np.abs(expected - iiwa.gravity(q)).max() > 1.0  # the orientation error makes a torque
    # a zero quaternion is rejected, the reference kept
    msg.pose.orientation.x = msg.pose.orientation.y = msg.pose.orientation.z = msg.pose.orientation.w = 0.0
    n0 = h.ctrl.n_rejected
    pub.publish(msg)
    assert wait_for(lambda: h.ctrl.n_rejected > n0)
    np.testing.assert_allclose(h.ctrl.ref.rot, R_d, atol=1e-12)


def _joint_msg(t: float, names=(), effort=()) -> JointState:
    msg = JointState()
    msg.header.stamp = rosutil.s_to_stamp(t)
    msg.name = list(names)
    msg.effort = [float(v) for v in effort]
    return msg


def test_detector_isolation_is_accommodated_from_the_next_state(harness) -> None:
    """accommodation_source detector: state k + 1 waits for the residual of state k; an isolation stamped k
    (it may arrive before the controller answered k) reconfigures the law from the answer to k + 1."""
    h = harness({"robot": "planar_3r", "law": "torque_fault_tolerant", "accommodation_source": "detector",
                 "gains.kp": [100.0], "gains.kd": [20.0], "gains.kd_null": 5.0})
    iso_pub = h.sim.create_publisher(JointState, "/collision/isolated_joint", rosutil.LATCHED_QOS)
    assert wait_for(lambda: iso_pub.get_subscription_count() >= 1
                    and h.sim.res_pub.get_subscription_count() >= 1), "detector topics not matched"
    names3, q0, zero = ["joint1", "joint2", "joint3"], [0.3, 1.0, 0.8], [0.0, 0.0, 0.0]
    first = h.sim.answer(0.0, q0, zero, names=names3)  # the first state does not wait
    assert first is not None and abs(first.effort[2]) > 1e-3  # torque_lq drives joint3 (gravity on link3)
    NO_ANSWER_S = 0.5  # an answer would come in milliseconds
    assert h.sim.answer(0.001, q0, zero, names=names3, timeout=NO_ANSWER_S) is None  # waits for residual 0
    iso_pub.publish(_joint_msg(0.001, ["joint3"]))  # the detector isolated joint3 at state 1
    assert wait_for(lambda: h.ctrl._isolated is not None)
    h.sim.res_pub.publish(_joint_msg(0.0, names3, zero))
    assert wait_for(lambda: any(rosutil.stamp_ns(c.header.stamp) == 1_000_000 for c in h.sim.cmds))
    second = next(c for c in h.sim.cmds if rosutil.stamp_ns(c.header.stamp) == 1_000_000)
    assert abs(second.effort[2]) > 1e-3  # state 1 itself is still answered by the unreconfigured law
    h.sim.res_pub.publish(_joint_msg(0.001, names3, zero))
    third = h.sim.answer(0.002, q0, zero, names=names3)
    assert third is not None and third.effort[2] == 0.0  # from state 2: tau_3 = 0
    assert h.ctrl.accommodated == [2]
    assert h.ctrl.diag.values.get("accommodated_joint") == "joint3"
    assert h.ctrl.diag.values.get("accommodation_time_s") == "0.002000"
    iso_pub.publish(_joint_msg(0.002, ["elbow"]))  # an unknown joint: rejected, the node carries on
    assert wait_for(lambda: h.ctrl.n_rejected == 1)
    h.sim.res_pub.publish(_joint_msg(0.002, names3, zero))
    assert h.sim.answer(0.003, q0, zero, names=names3) is not None


class WrenchSource(Node):
    """The simulator's F/T stream alone: ft_sensor/wrench, transient-local like the simulator's per-step streams."""

    def __init__(self, context: Context) -> None:
        super().__init__("fake_ft", context=context)
        self.pub = self.create_publisher(WrenchStamped, "/ft_sensor/wrench", rosutil.RECORDED_STREAM_QOS)

    def send(self, t: float, fx: float) -> None:
        msg = WrenchStamped()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.wrench.force.x = fx
        self.pub.publish(msg)


IMPEDANCE = {"law": "impedance", "gains.mass": [5.0, 5.0], "gains.kp": [500.0, 500.0], "gains.kd": [50.0, 50.0]}


def test_a_wrench_law_answers_state_0_with_a_wrench_published_before_it_matched() -> None:
    """The first wrench (stamp 0) is published before the controller exists; state 0 is answered with it, not with a
    zero wrench (the reader is transient-local and the first state waits for its wrench). Without any F/T
    publisher, the state is answered after WRENCH_DISCOVERY_S with a zero wrench, and the node says so."""
    from rc2_control.nodes.controller_node import WRENCH_DISCOVERY_S

    q0 = [0.3, 0.6]
    at_rest = RobotModel.from_robot("planar_2r").fk(np.array(q0))[:3, 3].tolist()  # set-point = the tip: no error
    answers: dict[str, np.ndarray] = {}
    for case in ("wrench", "no_sensor"):
        ros = PrivateRos(DOMAIN)
        try:
            if case == "wrench":
                ft = ros.add(WrenchSource(ros.context))
                ft.send(0.0, 40.0)
            params = {**IMPEDANCE, "setpoint.pose": at_rest}
            ctrl = ros.add(ControllerNode(context=ros.context,
                                          parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]))
            sim = ros.add(FakeSim(ros.context))
            ros.start()
            assert wait_for(lambda c=ctrl, f=sim: f.pub.get_subscription_count() >= 1
                            and c.cmd_pub.get_subscription_count() >= 1)
            t0 = time.monotonic()
            cmd = None
            while cmd is None and time.monotonic() - t0 < WAIT_S + WRENCH_DISCOVERY_S:
                cmd = sim.answer(0.0, q0, [0.0, 0.0], timeout=0.1)  # asked again every 0.1 s, as the simulator does
            assert cmd is not None, case
            if case == "no_sensor":
                assert time.monotonic() - t0 >= WRENCH_DISCOVERY_S * 0.9  # it waited for a sensor first
                assert ctrl.diag.values.get("ft_sensor") == "no publisher: zero wrench"
            answers[case] = np.asarray(cmd.effort)
        finally:
            ros.close()
    # 40 N along x through Jᵀ: the answers differ by at least a newton metre on some joint
    assert np.abs(answers["wrench"] - answers["no_sensor"]).max() > 1.0, answers
