"""The collision_detector node in-process, fed by a scripted publisher of synthetic joint states.

The states come from a semi-implicit Euler integration of RobotModel.forward_dynamics (the
simulator's scheme), so the node's residual must equal the pure MomentumResidual sample by sample.
Private rclpy context, executor in a thread, every wait bounded. ROS_DOMAIN_ID 45 or 46 (one per
pytest-xdist worker; collision range 45-49), localhost discovery.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from rc2_control.collision import point_jacobian
from rc2_control.model import RobotModel
from rc2_control.nodes.collision_detector_node import CollisionDetectorNode
from rc2_control.residual import MomentumResidual
from rc2_core import rosutil
from rc2_core.rosutil import ParameterError
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(45, 2, override="RC2_TEST_DOMAIN_COLLISION")  # one per pytest-xdist worker
use_domain(DOMAIN)

WAIT_S = 10.0  # bound for discovery and for a few hundred messages on a loaded 2-core machine
DT = 1e-3  # [s] joint-state period
# The node runs the same float64 code as the pure residual on the same numbers (only the transport of
# float64 values in between): equal up to rounding.
SAME_TOL = 1e-12  # [N m]
JOINTS = ["joint1", "joint2"]
wait_for = waiter(WAIT_S)  # its honesty is tested in tests/unit/test_support.py


def synthetic_run(steps: int, ext_on_s: float | None, fault_bias: float = 0.0, fault_on_s: float = np.inf):
    """planar_2r under a PD law; a 15 N tip force normal to link 2 from ext_on_s; bias fault on joint 2.

    Returns stamps t (N+1,), q, qd (N+1, 2), applied effort per state (N+1, 2: state k+1 carries the torque
    of interval k, state 0 zeros), commanded torque per interval (N, 2), and the tip force.
    """
    model = RobotModel.from_robot("planar_2r")
    q, v = np.array([0.3, 0.6]), np.zeros(2)
    Q, V, E, U = [q.copy()], [v.copy()], [np.zeros(2)], []
    F = None
    for k in range(steps):
        t = k * DT
        q_ref = np.array([0.3, 0.6]) + 0.4 * np.sin(2 * np.pi * t + np.array([0.0, 1.0]))
        u = model.gravity(q) + 150.0 * (q_ref - q) - 15.0 * v
        applied = u.copy()
        if t >= fault_on_s - 1e-12:
            applied[1] += fault_bias
        total = applied.copy()
        if ext_on_s is not None and t >= ext_on_s - 1e-12:
            c = q[0] + q[1]
            F = 15.0 * np.array([-np.sin(c), 0.0, np.cos(c)])  # normal to link 2 in the x-z plane [N]
            total += point_jacobian(model, q, "tip").T @ F
        v = v + DT * model.forward_dynamics(q, v, total)
        q = q + DT * v
        Q.append(q.copy())
        V.append(v.copy())
        E.append(applied)
        U.append(u)
    return np.arange(steps + 1) * DT, np.array(Q), np.array(V), np.array(E), np.array(U), F


class Feeder(Node):
    """Publishes states/commands, collects everything the detector publishes."""

    def __init__(self, context: Context) -> None:
        super().__init__("feeder", context=context)
        self.pub = self.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        self.cmd_pub = self.create_publisher(JointState, "/joint_commands", rosutil.STATE_QOS)
        self.res: list[JointState] = []
        self.detected: list[bool] = []
        self.wrench: list[WrenchStamped] = []
        self.diag: list[DiagnosticArray] = []
        self.isolated: list[JointState] = []
        self.create_subscription(JointState, "/collision/isolated_joint", self.isolated.append, rosutil.LATCHED_QOS)
        self.create_subscription(JointState, "/collision/residual", self.res.append, rosutil.STATE_QOS)
        self.create_subscription(Bool, "/collision/detected", lambda m: self.detected.append(m.data),
                                 rosutil.LATCHED_QOS)
        self.create_subscription(WrenchStamped, "/collision/wrench", self.wrench.append, 100)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 100)

    def state(self, t: float, q, qd, effort, names=JOINTS) -> None:
        msg = JointState()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.name = list(names)
        msg.position = [float(x) for x in q]
        msg.velocity = [float(x) for x in qd]
        msg.effort = [float(x) for x in effort]
        self.pub.publish(msg)

    def command(self, t: float, u) -> None:
        msg = JointState()
        msg.header.stamp = rosutil.s_to_stamp(t)
        msg.name = list(JOINTS)
        msg.effort = [float(x) for x in u]
        self.cmd_pub.publish(msg)

    def diag_value(self, key: str) -> str | None:
        for arr in reversed(self.diag):
            for st in arr.status:
                if st.name == "collision_detector":
                    for kv in st.values:
                        if kv.key == key:
                            return kv.value
        return None


class Harness(PrivateRos):
    def __init__(self, params: dict) -> None:
        super().__init__(DOMAIN)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = self.add(CollisionDetectorNode(context=self.context, parameter_overrides=overrides))
        self.feed = self.add(Feeder(self.context))
        self.start()
        need_cmd = params.get("torque_source") == "commanded"
        assert wait_for(lambda: self.feed.pub.get_subscription_count() >= 1
                        and self.node.res_pub.get_subscription_count() >= 1
                        and (not need_cmd or self.feed.cmd_pub.get_subscription_count() >= 1)
                        and len(self.feed.detected) >= 1), "graph not ready"


@pytest.fixture
def harness() -> Iterator[Callable[[dict], Harness]]:
    yield from closing_factory(Harness)


def pure_residual(Q, V, TAU) -> np.ndarray:
    res = MomentumResidual(RobotModel.from_robot("planar_2r"), 100.0)
    out = [res.step(Q[0], V[0], np.zeros(2), DT)]
    out += [res.step(Q[k], V[k], TAU[k - 1], DT) for k in range(1, len(Q))]
    return np.array(out)


def test_tip_collision_detected_isolated_identified(harness) -> None:
    h = harness({"robot": "planar_2r", "thresholds": [1.0], "gain": [100.0], "latch": True})
    t, Q, V, E, _U, F = synthetic_run(300, ext_on_s=0.2)
    assert not h.feed.detected[-1], "latched topic starts false"
    for k in range(len(t)):
        h.feed.state(t[k], Q[k], V[k], E[k])
    assert wait_for(lambda: len(h.feed.res) == len(t)), f"{len(h.feed.res)} residuals for {len(t)} states"
    stamps = [rosutil.stamp_ns(m.header.stamp) for m in h.feed.res]
    assert stamps == [rosutil.stamp_ns(rosutil.s_to_stamp(x)) for x in t]  # one per state, in order
    R = np.array([m.effort for m in h.feed.res])
    np.testing.assert_allclose(R, pure_residual(Q, V, E[1:]), atol=SAME_TOL)
    assert np.max(np.abs(R[: 201])) < 1e-8  # nothing before the force (perfect model)
    assert wait_for(lambda: h.feed.detected[-1] is True)
    assert wait_for(lambda: h.feed.diag_value("isolated_link") == "link2")
    t_det = float(h.feed.diag_value("detection_time_s"))
    assert 0.2 < t_det < 0.2 + 0.01  # 15 N at a ~1 m lever arm crosses 1 N m within a few ms at K_I = 100
    # identification at the tip (default contact point of link 2 = its distal end = tip)
    assert wait_for(lambda: len(h.feed.wrench) > 0)
    last = h.feed.wrench[-1]
    assert last.header.frame_id == "link2"
    F_hat = np.array([last.wrench.force.x, last.wrench.force.y, last.wrench.force.z])
    # after 100 ms = 10 time constants the residual lags the (rotating) force by ~ 1/K_I of its change
    assert np.linalg.norm(F_hat - F) < 0.05 * np.linalg.norm(F)
    # reset service clears the latch
    cli = h.feed.create_client(Trigger, "/collision_detector/reset")
    assert cli.wait_for_service(timeout_sec=WAIT_S)
    fut = cli.call_async(Trigger.Request())
    assert wait_for(fut.done)
    assert fut.result().success
    assert wait_for(lambda: h.feed.detected[-1] is False)


def test_gap_and_bad_messages_reported(harness) -> None:
    h = harness({"robot": "planar_2r"})
    t, Q, V, E, _U, _F = synthetic_run(20, ext_on_s=None)
    for k in range(len(t)):
        if k == 10:
            continue  # a lost sample
        h.feed.state(t[k], Q[k], V[k], E[k])
    assert wait_for(lambda: len(h.feed.res) == len(t) - 1)
    # a repeated stamp (the simulator asking again) gets the same answer again, integrated once
    h.feed.state(t[-1], Q[-1], V[-1], E[-1])
    assert wait_for(lambda: len(h.feed.res) == len(t))
    assert list(h.feed.res[-1].effort) == list(h.feed.res[-2].effort)
    assert h.feed.res[-1].header.stamp == h.feed.res[-2].header.stamp
    h.feed.state(t[-1] + DT, [np.nan, 0.0], [0.0, 0.0], [0.0, 0.0])
    h.feed.state(t[-1] + DT, [0.0], [0.0], [0.0])
    h.feed.state(t[-1] + DT, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], names=["a", "b"])
    assert wait_for(lambda: h.node.n_rejected == 3), f"rejected {h.node.n_rejected}"
    assert h.node.n_gaps == 1 and h.node.n_missing_samples == 1
    # the node survives and keeps working; permuted names are reordered
    k = len(t)
    h.feed.state(k * DT, Q[-1][::-1], V[-1][::-1], E[-1][::-1], names=JOINTS[::-1])
    assert wait_for(lambda: len(h.feed.res) == len(t) + 1)
    assert wait_for(lambda: h.feed.diag_value("gaps") == "1")


def test_commanded_torque_isolates_actuator_fault(harness) -> None:
    """Bias fault of 3 N m on actuator 2 from 0.15 s: seen only with the commanded torque, on joint 2."""
    h = harness({"robot": "planar_2r", "torque_source": "commanded", "thresholds": [0.5], "latch": True})
    t, Q, V, E, U, _F = synthetic_run(300, ext_on_s=None, fault_bias=3.0, fault_on_s=0.15)
    for k in range(len(t)):
        h.feed.state(t[k], Q[k], V[k], E[k])
        if k < len(U):
            if k % 7 == 3:  # now and then the command arrives after the next state: the node must wait
                continue
            h.feed.command(t[k], U[k])
        if k % 7 == 4:
            h.feed.command(t[k - 1], U[k - 1])
    assert wait_for(lambda: len(h.feed.res) == len(t)), f"{len(h.feed.res)} of {len(t)}"
    R = np.array([m.effort for m in h.feed.res])
    np.testing.assert_allclose(R, pure_residual(Q, V, U), atol=SAME_TOL)
    assert np.max(np.abs(R[:, 0])) < 1e-8  # joint 1 untouched (decoupled residual, 002 eq. (179))
    assert abs(R[-1, 1] - 3.0) < 3.0 * np.exp(-100 * 0.14) + 1e-6  # r -> u_applied - u_cmd = +3 N m
    assert wait_for(lambda: h.feed.diag_value("isolated_link") == "link2")
    t_det = float(h.feed.diag_value("detection_time_s"))
    assert 0.15 < t_det < 0.16  # 0.5/3 of the step: ~2 ms at K_I = 100 1/s
    assert h.node.n_missing_commands == 0
    # /collision/isolated_joint: the joint, stamped with the state whose residual first crossed the threshold
    assert wait_for(lambda: len(h.feed.isolated) == 1)
    iso = h.feed.isolated[0]
    assert list(iso.name) == ["joint2"]
    first = int(np.argmax(np.abs(R[:, 1]) > 0.5))
    assert rosutil.stamp_ns(iso.header.stamp) == rosutil.stamp_ns(h.feed.res[first].header.stamp)
    assert f"{rosutil.stamp_to_s(iso.header.stamp):.6f}" == h.feed.diag_value("detection_time_s")
    # a reset releases it: an empty name list
    cli = h.feed.create_client(Trigger, "/collision_detector/reset")
    assert cli.wait_for_service(timeout_sec=WAIT_S)
    fut = cli.call_async(Trigger.Request())
    assert wait_for(fut.done) and fut.result().success
    assert wait_for(lambda: len(h.feed.isolated) == 2)
    assert list(h.feed.isolated[1].name) == []


def test_commands_sent_before_the_detector_matched_are_not_lost() -> None:
    """A transient-local command publisher (the controller) that answered before the detector matched it.

    Nothing in the lockstep start-up checks that the controller has matched the detector's command reader
    when it answers state 0; the detector's transient-local reader gets those first commands from the
    publisher's history. With only a volatile reader they are lost and the residual waits for them.
    """
    t, Q, V, E, U, _F = synthetic_run(20, ext_on_s=None, fault_bias=0.0, fault_on_s=1.0)
    ros = PrivateRos(DOMAIN)
    try:
        early = ros.add(Node("early_controller", context=ros.context))
        pub = early.create_publisher(JointState, "/joint_commands", rosutil.RECORDED_STREAM_QOS)
        for k in range(len(U)):  # every command published before the detector exists
            msg = JointState()
            msg.header.stamp = rosutil.s_to_stamp(t[k])
            msg.name = list(JOINTS)
            msg.effort = [float(x) for x in U[k]]
            pub.publish(msg)
        node = ros.add(CollisionDetectorNode(context=ros.context, parameter_overrides=[
            Parameter("robot", value="planar_2r"), Parameter("torque_source", value="commanded")]))
        feed = ros.add(Feeder(ros.context))
        ros.start()
        assert wait_for(lambda: feed.pub.get_subscription_count() >= 1 and node.res_pub.get_subscription_count() >= 1)
        for k in range(len(t)):
            feed.state(t[k], Q[k], V[k], E[k])
        assert wait_for(lambda: len(feed.res) == len(t)), f"{len(feed.res)} residuals for {len(t)} states"
        R = np.array([m.effort for m in feed.res])
        np.testing.assert_allclose(R, pure_residual(Q, V, U), atol=SAME_TOL)
        assert node.n_missing_commands == 0 and node.exit_status == 0
    finally:
        ros.close()


def test_lost_command_with_state_asked_again_falls_back_and_fails_the_run(harness) -> None:
    """The simulator repeats a state whose interval command never reached the detector (a later one did):
    the detector answers at once with the applied effort instead of holding the loop, and counts the loss."""
    h = harness({"robot": "planar_2r", "torque_source": "commanded"})
    t, Q, V, E, U, _F = synthetic_run(5, ext_on_s=None)
    h.feed.state(t[0], Q[0], V[0], E[0])
    assert wait_for(lambda: len(h.feed.res) == 1)
    # the command for t0 is lost; the one for t1 arrives; state 1 waits for the command of [t0, t1)
    h.feed.state(t[1], Q[1], V[1], E[1])
    h.feed.command(t[1], U[1])
    assert not wait_for(lambda: len(h.feed.res) == 2, timeout=0.3), "answered without the command"
    h.feed.state(t[1], Q[1], V[1], E[1])  # asked again
    assert wait_for(lambda: len(h.feed.res) == 2), "the repeated state was not answered"
    assert h.node.n_missing_commands == 1 and h.node.exit_status == 1
    h.feed.state(t[2], Q[2], V[2], E[2])  # the next interval has its command: back to normal
    assert wait_for(lambda: len(h.feed.res) == 3)
    assert h.node.n_missing_commands == 1


def test_bad_parameters_refused() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        for params in ({"robot": "planar_2r", "thresholds": [1.0, 2.0, 3.0]},
                       {"robot": "planar_2r", "torque_source": "both"},
                       {"robot": "nope"},
                       {"robot": "planar_2r", "contact_frames": ["link1", "nolink"]}):
            with pytest.raises(ParameterError):
                CollisionDetectorNode(context=context,
                                      parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    finally:
        rclpy.try_shutdown(context=context)
