"""The sim node in-process: lockstep against forward dynamics, bad input, clamping, timeouts, faults, camera.

A private rclpy context holds the sim node (its stepping loop in a thread, as ``spin`` runs it) and a
small driver node that answers every state. Every wait is bounded. ROS_DOMAIN_ID from the sim range
(1-9): 1 or 2 depending on the pytest-xdist worker; localhost discovery.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from rc2_control.model import RobotModel
from rc2_core import rosutil
from rc2_sim.nodes.sim_node import SimNode, spin
from tests.support import PrivateRos, closing_factory, domain_id, use_domain, waiter

DOMAIN = domain_id(1, 2)  # one per pytest-xdist worker
use_domain(DOMAIN)

WAIT_S = 15.0  # discovery + a few hundred lockstep steps on a loaded 2-core machine
# The node publishes float64 states computed by pybullet, which integrates the same model as
# Pinocchio's ABA with the same semi-implicit Euler step: agreement is at round-off (~1e-15).
FD_TOL = 1e-9
DT = 1e-3
JOINTS = ["joint1", "joint2"]

Policy = Callable[[int, JointState], "JointState | None"]
wait_for = waiter(WAIT_S, period=0.002)


def command(stamp: Any, values: list[float], names: list[str] | None = None, field: str = "effort") -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(JOINTS if names is None else names)
    setattr(msg, field, [float(v) for v in values])
    return msg


class Driver(Node):
    """Answers each /joint_states with ``policy(k, state)`` (None = no answer); records what it sees.

    Like every lockstep participant it answers a repeated state (same stamp: the sim asking again)
    as state k again: ``states`` holds each stamp once, ``repeats`` the repetitions.
    """

    def __init__(self, context: Context, policy: Policy) -> None:
        super().__init__("driver", context=context)
        self.policy = policy
        self.states: list[JointState] = []
        self.repeats: list[JointState] = []
        self.clocks: list[Clock] = []
        self.wrenches: list[WrenchStamped] = []
        self.diags: list[DiagnosticArray] = []
        self.images: list[Image] = []
        self.infos: list[CameraInfo] = []
        self.depths: list[Image] = []
        self.pub = self.create_publisher(JointState, "/joint_commands", rosutil.STATE_QOS)
        self.wrench_pub = self.create_publisher(WrenchStamped, "sim/external_wrench", 10)
        self.create_subscription(JointState, "/joint_states", self.on_state, rosutil.STATE_QOS)
        self.create_subscription(Clock, "/clock", self.clocks.append, rosutil.CLOCK_QOS)
        self.create_subscription(WrenchStamped, "ground_truth/external_wrench", self.wrenches.append,
                                 rosutil.STATE_QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diags.append, 100)
        self.create_subscription(Image, "camera/image_raw", self.images.append, 10)
        self.create_subscription(CameraInfo, "camera/camera_info", self.infos.append, 10)
        self.create_subscription(Image, "camera/depth/image_raw", self.depths.append, 10)

    def on_state(self, msg: JointState) -> None:
        if self.states and self.states[-1].header.stamp == msg.header.stamp:
            self.repeats.append(msg)
            k = len(self.states) - 1
        else:
            k = len(self.states)
            self.states.append(msg)
        reply = self.policy(k, msg)
        if reply is not None:
            self.pub.publish(reply)

    def diag_values(self) -> dict[str, str]:
        """Key/values of the sim's latest diagnostics status."""
        for arr in reversed(self.diags):
            for st in arr.status:
                if st.name == "sim":
                    return {kv.key: kv.value for kv in st.values} | {"_message": st.message}
        return {}


class Harness(PrivateRos):
    def __init__(self, params: dict[str, Any], policy: Policy) -> None:
        super().__init__(DOMAIN)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.sim = SimNode(context=self.context, parameter_overrides=overrides)
        self.driver = self.add(Driver(self.context, policy))
        self.start()
        self.sim_thread = threading.Thread(target=spin, args=(self.sim,), daemon=True)
        self.sim_thread.start()

    def states_until(self, n: int, timeout: float = WAIT_S) -> list[JointState]:
        assert wait_for(lambda: len(self.driver.states) >= n, timeout), (
            f"only {len(self.driver.states)} of {n} states")
        return self.driver.states[:n]

    def close(self) -> None:
        self.sim._stop.set()
        self.sim_thread.join(3.0)
        assert not self.sim_thread.is_alive(), "sim loop did not stop"
        self.stop_executor()
        self.sim.close()
        self.sim.destroy_node()
        self.destroy()  # the driver


@pytest.fixture
def harness() -> Iterator[Callable[..., Harness]]:
    yield from closing_factory(Harness)


def arrays(states: list[JointState]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([rosutil.stamp_ns(s.header.stamp) for s in states]) * 1e-9
    return (t, np.array([s.position for s in states]), np.array([s.velocity for s in states]),
            np.array([s.effort for s in states]))


def torque_policy(fn: Callable[[int], list[float]], until: int = 10**9) -> Policy:
    return lambda k, s: command(s.header.stamp, fn(k)) if k < until else None


# --- lockstep against the model ---------------------------------------------------------------------


def test_lockstep_states_follow_forward_dynamics(harness) -> None:
    """Issue 2: drive the sim with a test publisher in lockstep, check the states against forward_dynamics."""
    model = RobotModel.from_robot("planar_2r")
    n_steps = 300

    def tau(k: int) -> list[float]:
        return [3.0 * math.sin(0.02 * k), -1.0 + 0.01 * k]

    h = harness({"robot": "planar_2r", "initial_position": [0.2, -0.4], "viscous_friction": [0.1, 0.1]},
                torque_policy(tau))
    _t, q, qd, eff = arrays(h.states_until(n_steps + 1))
    # stamps t_k = k dt exactly (integer nanoseconds)
    assert [rosutil.stamp_ns(s.header.stamp) for s in h.driver.states[: n_steps + 1]] == [
        k * 1_000_000 for k in range(n_steps + 1)]
    np.testing.assert_array_equal(q[0], [0.2, -0.4])
    np.testing.assert_array_equal(eff[0], [0.0, 0.0])  # nothing applied before step 0
    fv = np.array([0.1, 0.1])  # 001 free-swing friction, explicit, excluded from the effort
    for k in range(n_steps):
        np.testing.assert_array_equal(eff[k + 1], tau(k))  # effort = actuator torque applied in step k
        qdd = model.forward_dynamics(q[k], qd[k], eff[k + 1] - fv * qd[k])
        qd_next = qd[k] + DT * qdd
        assert np.max(np.abs(qd[k + 1] - qd_next)) < FD_TOL, k
        assert np.max(np.abs(q[k + 1] - (q[k] + DT * qd_next))) < FD_TOL, k
    assert np.max(np.abs(q[-1] - q[0])) > 0.05  # it moved


# A peer that stops answering must hold the sim back: over this window (wall) no further state may come.
PEER_STALL_WINDOW_S = 0.3


def test_lockstep_peers_hold_each_step_until_they_answer(harness) -> None:
    """With ``lockstep_peers`` the sim steps only once the command AND every peer answered the state."""
    holder: dict[str, Any] = {"pub": None, "answer_until": 3}

    def policy(k: int, s: JointState) -> JointState:
        if holder["pub"] is not None and k <= holder["answer_until"]:
            holder["pub"].publish(command(s.header.stamp, [0.0, 0.0]))
        return command(s.header.stamp, [0.0, 0.0])

    h = harness({"robot": "planar_2r", "lockstep_peers": ["/peer"], "lockstep_timeout_s": 60.0}, policy)
    holder["pub"] = h.driver.create_publisher(JointState, "/peer", rosutil.STATE_QOS)
    h.states_until(5)  # states 0..4: state 4 follows the peer's answer to state 3
    time.sleep(PEER_STALL_WINDOW_S)  # the window in which nothing may happen (not a readiness wait)
    assert len(h.driver.states) == 5, "the sim stepped past a state its peer had not answered"
    holder["answer_until"] = 10**9
    holder["pub"].publish(command(h.driver.states[4].header.stamp, [0.0, 0.0]))  # answer the pending state
    h.states_until(20)
    assert h.sim.counts["lockstep_timeouts"] == 0


def test_a_lost_answer_is_asked_for_again_not_waited_out(harness) -> None:
    """An answer lost in a discovery race: the sim republishes the state (same stamp, same content) until
    one arrives, so the run goes on long before any lockstep timeout."""
    dropped: list[int] = []

    def policy(k: int, s: JointState) -> JointState | None:
        if k in (0, 3) and k not in dropped:
            dropped.append(k)
            return None  # lost
        return command(s.header.stamp, [0.0, 0.0])

    h = harness({"robot": "planar_2r", "lockstep_timeout_s": 60.0, "republish_period_s": 0.05}, policy)
    h.states_until(6)
    assert dropped == [0, 3]
    assert len(h.driver.repeats) >= 2
    for r in h.driver.repeats:
        orig = next(s for s in h.driver.states if s.header.stamp == r.header.stamp)
        assert list(r.position) == list(orig.position) and list(r.velocity) == list(orig.velocity)
    assert h.sim.counts["lockstep_timeouts"] == 0 and h.sim.counts["republished_states"] >= 2


def test_stamps_rebuilt_from_float_seconds_match_their_step(harness) -> None:
    """A client that rebuilds the stamp from float seconds may be 1 ns off: still the same step, no stall."""

    def policy(k: int, s: JointState) -> JointState:
        ns = rosutil.stamp_ns(s.header.stamp) + (1 if k % 2 else -1)
        stamp = rosutil.s_to_stamp(0.0)
        stamp.sec, stamp.nanosec = divmod(max(ns, 0), 1_000_000_000)
        return command(stamp, [0.0, 0.0])

    h = harness({"robot": "planar_2r", "lockstep_timeout_s": 60.0}, policy)
    h.states_until(20)
    assert h.sim.counts["mismatched_stamps"] == 0 and h.sim.counts["lockstep_timeouts"] == 0


def test_commands_stamped_for_no_state_are_reported_clearly(harness) -> None:
    """A controller stamping with its own clock after state 0: a clear error naming both stamps, /diagnostics
    says so, and each such step gets the safe behaviour after the lockstep timeout (never the bad command)."""

    def policy(k: int, s: JointState) -> JointState:
        stamp = s.header.stamp if k == 0 else rosutil.s_to_stamp(1000.0 + 0.37e-3 + k)
        return command(stamp, [0.0, 0.0])

    h = harness({"robot": "planar_2r", "lockstep_timeout_s": 0.2}, policy)
    h.states_until(3, timeout=WAIT_S)
    assert h.sim.counts["mismatched_stamps"] >= 1 and h.sim.counts["lockstep_timeouts"] >= 1
    assert wait_for(lambda: any("stamped for no state" in st.message for d in h.driver.diags for st in d.status))


def test_a_start_up_that_never_completes_ends_with_a_clear_error(harness) -> None:
    """No answer to state 0 within startup_timeout_s: the loop ends, exit status 1, the error names the topic."""
    h = harness({"robot": "planar_2r", "startup_timeout_s": 1.0}, lambda k, s: None)
    h.sim_thread.join(WAIT_S)
    assert not h.sim_thread.is_alive(), "the sim still waits after its start-up timeout"
    assert h.sim.exit_status == 1
    assert h.sim.counts["republished_states"] >= 5  # asked again every republish_period_s meanwhile


def test_clock_is_published_every_clock_every_steps(harness) -> None:
    h = harness({"robot": "pendulum", "clock_every": 10}, lambda k, s: command(s.header.stamp, [0.0], ["joint1"]))
    h.states_until(105)
    assert wait_for(lambda: len(h.driver.clocks) >= 11)
    ns = [rosutil.stamp_ns(c.clock) for c in h.driver.clocks[:11]]
    assert ns == [k * 10_000_000 for k in range(11)]  # 100 Hz of sim time at 1 kHz physics


def test_clock_defaults_to_about_100_hz_whatever_the_physics_rate(harness) -> None:
    """clock_every = 0 (default): /clock every round(rate_hz / 100) steps, i.e. 100 Hz of sim time at 500 Hz."""
    h = harness({"robot": "pendulum", "rate_hz": 500.0}, lambda k, s: command(s.header.stamp, [0.0], ["joint1"]))
    h.states_until(30)
    assert wait_for(lambda: len(h.driver.clocks) >= 5)
    ns = [rosutil.stamp_ns(c.clock) for c in h.driver.clocks[:5]]
    assert ns == [k * 10_000_000 for k in range(5)]


# --- bad input ---------------------------------------------------------------------------------------


BAD_COMMANDS: list[tuple[str, Callable[[Any], JointState], str]] = [
    ("nan", lambda st: command(st, [float("nan"), 1.0]), "non-finite"),
    ("inf", lambda st: command(st, [float("inf"), 1.0]), "non-finite"),
    ("wrong_length", lambda st: command(st, [1.0, 2.0, 3.0], ["joint1", "joint2", "joint3"]), "unknown joint"),
    ("names_values_mismatch", lambda st: command(st, [1.0], ["joint1", "joint2"]), "names but"),
    ("unnamed_short", lambda st: command(st, [1.0], []), "wrong length"),
    ("unknown_name", lambda st: command(st, [1.0, 2.0], ["joint1", "elbow"]), "unknown joint"),
    ("empty", lambda st: command(st, [], []), "empty"),
]


@pytest.mark.parametrize(("case", "make_bad", "reason"), BAD_COMMANDS, ids=[c[0] for c in BAD_COMMANDS])
def test_bad_command_is_rejected_and_last_valid_kept(harness, case: str, make_bad, reason: str) -> None:
    good = [2.0, -1.0]

    def policy(k: int, s: JointState) -> JointState | None:
        if k < 5:
            return command(s.header.stamp, good)
        if k < 10:
            return make_bad(s.header.stamp)
        return command(s.header.stamp, [0.5, 0.5])

    h = harness({"robot": "planar_2r"}, policy)
    _t, _q, _qd, eff = arrays(h.states_until(13))
    for k in range(6, 11):  # states after the steps answered with a bad command: last valid kept
        np.testing.assert_array_equal(eff[k], good)
    np.testing.assert_array_equal(eff[11], [0.5, 0.5])  # a valid command is taken again at once
    assert h.sim.counts["rejected"] == 5
    assert reason in h.sim.last_reject
    # /diagnostics says so at once (the status message changes to name the rejection) ...
    assert wait_for(lambda: any(reason in st.message and st.level == DiagnosticStatus.WARN
                                for arr in h.driver.diags for st in arr.status if st.name == "sim"))
    if case == "nan":  # ... and its counters (republished once per second of sim time: checked once)
        assert wait_for(lambda: h.driver.diag_values().get("rejected") == "5")
        assert reason in h.driver.diag_values().get("last_reject", "")


def test_a_subset_of_named_joints_updates_only_those(harness) -> None:
    """`rc2 topic pub /joint_commands ... "{name: [joint1], effort: [1.0]}"`: unnamed joints keep their command."""

    def policy(k: int, s: JointState) -> JointState:
        if k < 3:
            return command(s.header.stamp, [2.0, -1.0])
        return command(s.header.stamp, [5.0], ["joint2"])

    h = harness({"robot": "planar_2r"}, policy)
    _t, _q, _qd, eff = arrays(h.states_until(6))
    np.testing.assert_array_equal(eff[3], [2.0, -1.0])
    np.testing.assert_array_equal(eff[5], [2.0, 5.0])
    assert h.sim.counts["rejected"] == 0


def test_permuted_names_are_reordered(harness) -> None:
    h = harness({"robot": "planar_2r"}, lambda k, s: command(s.header.stamp, [7.0, 3.0], ["joint2", "joint1"]))
    _t, _q, _qd, eff = arrays(h.states_until(3))
    np.testing.assert_array_equal(eff[2], [3.0, 7.0])


def test_effort_beyond_limit_is_clamped_and_reported(harness) -> None:
    h = harness({"robot": "planar_2r"}, lambda k, s: command(s.header.stamp, [250.0, -1e9]))
    _t, _q, _qd, eff = arrays(h.states_until(4))
    np.testing.assert_array_equal(eff[1], [100.0, -100.0])  # URDF effort limits of planar_2r
    assert h.sim.counts["clamped_steps"] >= 3
    assert wait_for(lambda: "clamped" in h.driver.diag_values().get("_message", ""))


# Lockstep timeout: the wait is 0.05 s of wall time per step; a few steps must go by in well under WAIT_S.
LOCKSTEP_TIMEOUT_S = 0.05


@pytest.mark.parametrize("behaviour", ["zero_torque", "brake", "hold"])
def test_lockstep_timeout_applies_the_safe_behaviour(harness, behaviour: str) -> None:
    model = RobotModel.from_robot("planar_2r")
    h = harness({"robot": "planar_2r", "lockstep_timeout_s": LOCKSTEP_TIMEOUT_S, "safe_behaviour": behaviour,
                 "initial_position": [0.3, 0.2], "initial_velocity": [0.5, -0.5]},
                torque_policy(lambda k: [20.0, 5.0], until=3))
    _t, q, qd, eff = arrays(h.states_until(8))
    np.testing.assert_array_equal(eff[3], [20.0, 5.0])
    for k in range(4, 8):  # steps 3.. had no answer
        if behaviour == "zero_torque":
            np.testing.assert_array_equal(eff[k], [0.0, 0.0])
        elif behaviour == "brake":
            np.testing.assert_allclose(eff[k], -h.sim.p.brake_damping * qd[k - 1], atol=1e-12)
        else:  # hold the position of the first timed-out step: gravity + PD
            expected = (model.gravity(q[k - 1]) + h.sim.p.hold_kp * (q[3] - q[k - 1]) - h.sim.p.hold_kd * qd[k - 1])
            np.testing.assert_allclose(eff[k], expected, atol=1e-9)
    assert h.sim.counts["lockstep_timeouts"] >= 4
    assert wait_for(lambda: int(h.driver.diag_values().get("lockstep_timeouts", "0")) >= 4)


# Free-running is paced by the wall clock, so the one command's round trip must fit in sim time: paced at
# real time, it has 0.3 s (a loaded machine answers in milliseconds); as fast as possible it would not.
FREE_RUN_S = 0.5
CMD_TIMEOUT_S = 0.1


def test_command_timeout_in_free_running_mode(harness) -> None:
    """Free-running: without a valid command for command_timeout_s, the sim applies its safe behaviour."""
    h = harness({"robot": "planar_2r", "lockstep": False, "real_time_factor": 1.0, "command_timeout_s": CMD_TIMEOUT_S,
                 "safe_behaviour": "zero_torque", "max_time_s": FREE_RUN_S},
                lambda k, s: command(s.header.stamp, [30.0, 30.0]) if k == 0 else None)
    assert wait_for(lambda: not h.sim_thread.is_alive()), "max_time_s did not stop the sim"
    states = h.states_until(round(FREE_RUN_S / DT) + 1)
    _t, _q, _qd, eff = arrays(states)
    assert any(np.array_equal(e, [30.0, 30.0]) for e in eff), "the one command was never applied"
    assert np.array_equal(eff[-1], [0.0, 0.0])
    # at least the last FREE_RUN_S - CMD_TIMEOUT_S - 0.1 s (the command's latest arrival) were safe steps
    assert h.sim.counts["safe_steps"] >= round((FREE_RUN_S - CMD_TIMEOUT_S - 0.1) / DT)


# --- faults, disturbances, camera ------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "value", "expected"), [
    ("total", 0.0, 0.0), ("partial", 0.25, 10.0), ("saturation", 12.0, 12.0), ("bias", 3.0, 43.0)])
def test_fault_parameters_change_the_applied_effort(harness, kind: str, value: float, expected: float) -> None:
    """002 §20.1 fault types, from t = fault.start_s = 0.005 s on joint2."""
    h = harness({"robot": "planar_2r", "fault.joint": "joint2", "fault.type": kind, "fault.value": value,
                 "fault.start_s": 0.005}, lambda k, s: command(s.header.stamp, [20.0, 40.0]))
    _t, _q, _qd, eff = arrays(h.states_until(10))
    for k in range(1, 6):  # steps 0..4 start before 0.005 s
        np.testing.assert_array_equal(eff[k], [20.0, 40.0])
    for k in range(6, 10):
        np.testing.assert_array_equal(eff[k], [20.0, expected])


def test_external_wrench_topic_and_ground_truth(harness) -> None:
    model = RobotModel.from_robot("planar_2r")
    h = harness({"robot": "planar_2r", "initial_position": [0.0, 0.0]}, torque_policy(lambda k: [0.0, 0.0], until=5))
    h.states_until(6)  # states 0..5; state 5 is not answered, so the sim waits there (no race on n0)
    w = WrenchStamped()
    w.header.frame_id = "tip"
    w.wrench.force.z = 5.0  # world frame, at the tip's origin
    assert wait_for(lambda: h.sim.count_publishers("sim/external_wrench") >= 1)
    h.driver.wrench_pub.publish(w)
    assert wait_for(lambda: "topic" in h.sim.sim.wrenches)
    h.driver.policy = lambda k, s: command(s.header.stamp, [0.0, 0.0])
    assert len(h.driver.states) == 6
    h.driver.pub.publish(command(h.driver.states[5].header.stamp, [0.0, 0.0]))  # release the waiting step
    n0 = 6
    states = h.states_until(n0 + 3)
    _t, q, qd, eff = arrays(states)
    k = n0  # state n0 came out of a step with the wrench applied
    J = model.jacobian(q[k - 1], "tip")[:3]
    qdd = model.forward_dynamics(q[k - 1], qd[k - 1], eff[k] + J.T @ np.array([0.0, 0.0, 5.0]))
    np.testing.assert_allclose(qd[k], qd[k - 1] + DT * qdd, atol=FD_TOL)
    assert wait_for(lambda: any(m.header.frame_id == "tip" for m in h.driver.wrenches))
    gt = next(m for m in h.driver.wrenches if m.header.frame_id == "tip")
    assert (gt.wrench.force.x, gt.wrench.force.y, gt.wrench.force.z) == (0.0, 0.0, 5.0)
    assert h.driver.wrenches[0].header.frame_id == "" and h.driver.wrenches[0].wrench.force.z == 0.0


def test_bad_external_wrench_is_rejected(harness) -> None:
    h = harness({"robot": "planar_2r"}, torque_policy(lambda k: [0.0, 0.0]))
    h.states_until(2)
    assert wait_for(lambda: h.sim.count_publishers("sim/external_wrench") >= 1)
    w = WrenchStamped()
    w.header.frame_id = "no_such_link"
    w.wrench.force.x = 1.0
    h.driver.wrench_pub.publish(w)
    assert wait_for(lambda: h.sim.counts["rejected_wrenches"] == 1)
    assert "topic" not in h.sim.sim.wrenches


def test_camera_publishes_rgb8_images_and_camera_info(harness) -> None:
    h = harness({"robot": "planar_2r", "camera.enabled": True, "camera.width": 64, "camera.height": 48,
                 "camera.fx": 60.0, "camera.fy": 60.0, "camera.cx": 32.0, "camera.cy": 24.0, "camera.rate_hz": 100.0,
                 "camera.depth": True}, torque_policy(lambda k: [0.0, 0.0]))
    h.states_until(25)
    assert wait_for(lambda: len(h.driver.images) >= 2 and len(h.driver.infos) >= 2 and len(h.driver.depths) >= 1)
    img, info, depth = h.driver.images[0], h.driver.infos[0], h.driver.depths[0]
    assert (img.width, img.height, img.encoding, img.step, len(img.data)) == (64, 48, "rgb8", 192, 64 * 48 * 3)
    assert list(info.k) == [60.0, 0.0, 32.0, 0.0, 60.0, 24.0, 0.0, 0.0, 1.0]
    assert rosutil.stamp_ns(h.driver.images[1].header.stamp) == 10_000_000  # 100 Hz of sim time
    assert (depth.encoding, depth.step, len(depth.data)) == ("32FC1", 4 * 64, 4 * 64 * 48)
    z = np.frombuffer(bytes(depth.data), dtype="<f4").reshape(48, 64)
    # default camera 3 m in front of the x-z plane (y = -3): the nearest thing it sees is the base's
    # cylinder (axis along y, length 0.08 m in planar_2r.urdf), front face at y = -0.04, i.e. 2.96 m
    ARM_DEPTH_TOL_M = 5e-3  # depth-buffer resolution at 3 m (cf. tests/unit/test_sim_camera.py)
    assert abs(float(z.min()) - 2.96) < ARM_DEPTH_TOL_M
    assert float(z.max()) == pytest.approx(20.0, rel=1e-4)  # background at the far plane


def test_bad_parameters_refuse_to_start() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        for params, text in (({"robot": "no_such_robot"}, "no_such_robot"),
                             ({"command_mode": "position"}, "command_mode"),
                             ({"initial_position": [1.0, 2.0, 3.0]}, "initial_position"),
                             ({"fault.joint": "elbow", "fault.type": "total"}, "fault.joint"),
                             ({"fault.joint": "joint1", "fault.type": "partial", "fault.value": 2.0}, "efficiency"),
                             ({"obstacles": ["wall"], "obstacle.wall.shape": "cone"}, "shape"),
                             ({"disturbance.link": "nowhere"}, "nowhere"),
                             ({"robot": "diffdrive"}, "fixed-base robots only")):
            with pytest.raises(ValueError, match=text):
                SimNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    finally:
        rclpy.try_shutdown(context=context)


# --- velocity modes, obstacles, services ------------------------------------------------------------


def test_velocity_mode_integrates_the_commanded_velocity(harness) -> None:
    """Kinematic robot: q_{k+1} = q_k + dt qd_cmd, the command in the JointState velocity field."""
    h = harness({"robot": "planar_2r", "command_mode": "velocity", "initial_position": [0.1, 0.2]},
                lambda k, s: command(s.header.stamp, [0.5, -20.0], field="velocity"))
    _t, q, qd, _eff = arrays(h.states_until(11))
    np.testing.assert_array_equal(qd[10], [0.5, -10.0])  # joint 2 clamped to its 10 rad/s URDF limit
    np.testing.assert_allclose(q[10], [0.1 + 10 * DT * 0.5, 0.2 - 10 * DT * 10.0], atol=1e-12)
    assert h.sim.counts["clamped_steps"] >= 10  # every step so far


def test_velocity_pd_mode_reaches_the_commanded_velocity(harness) -> None:
    """001 Task 2: torque robot with an inner PD velocity loop + gravity compensation (2 % band)."""
    ref = [0.2, -0.1]
    h = harness({"robot": "planar_2r", "command_mode": "velocity_pd", "initial_position": [0.3, 0.7]},
                lambda k, s: command(s.header.stamp, ref, field="velocity"))
    _t, _q, qd, eff = arrays(h.states_until(101))
    np.testing.assert_allclose(qd[100], ref, rtol=0.02)
    assert np.all(np.abs(eff[100]) > 0.1)  # torques, not velocities, are applied and reported


def test_obstacle_from_parameters_reports_contact_on_ground_truth(harness) -> None:
    """A box beside the hanging pendulum's rod; the rod is pushed into it (cf. unit contact test)."""
    h = harness({"robot": "pendulum", "obstacles": ["wall"], "obstacle.wall.shape": "box",
                 "obstacle.wall.position": [0.9, 0.0, -1.0], "obstacle.wall.size": [0.2, 0.5, 0.5]},
                lambda k, s: command(s.header.stamp, [60.0], ["joint1"]))
    h.states_until(800)
    assert wait_for(lambda: any(m.header.frame_id == "rod" for m in h.driver.wrenches))
    hit = next(m for m in h.driver.wrenches if m.header.frame_id == "rod")
    assert hit.wrench.force.x < 0.0  # the wall pushes the rod back towards -x


def test_reset_and_pause_services(harness) -> None:
    from std_srvs.srv import SetBool, Trigger

    h = harness({"robot": "planar_2r", "initial_position": [0.4, 0.0]}, torque_policy(lambda k: [30.0, 0.0]))
    h.states_until(50)
    reset = h.driver.create_client(Trigger, "sim/reset")
    pause = h.driver.create_client(SetBool, "sim/pause")
    assert reset.wait_for_service(timeout_sec=WAIT_S) and pause.wait_for_service(timeout_sec=WAIT_S)
    fut = pause.call_async(SetBool.Request(data=True))
    assert wait_for(fut.done) and fut.result().success
    n_paused = len(h.driver.states)
    PAUSE_CHECK_S = 0.3  # hundreds of steps would go by in this time if the sim were running
    assert not wait_for(lambda: len(h.driver.states) > n_paused + 1, PAUSE_CHECK_S)
    fut = reset.call_async(Trigger.Request())
    assert wait_for(fut.done) and fut.result().success
    # Still paused: no state can arrive now, so the count is exact. The pending step completes on
    # resume, then the reset applies before the next publication: state n is the initial state.
    n = len(h.driver.states)
    fut = pause.call_async(SetBool.Request(data=False))
    assert wait_for(fut.done)
    states = h.states_until(n + 3)
    _t, q, qd, _eff = arrays(states)
    assert np.array_equal(q[n], [0.4, 0.0]) and np.array_equal(qd[n], [0.0, 0.0]), (q[n - 1:n + 3], qd[n - 1:n + 3])
    ts = [rosutil.stamp_ns(s.header.stamp) for s in states]
    assert ts == sorted(ts) and len(set(ts)) == len(ts)  # time runs on through the reset


def test_scripted_disturbance_in_the_link_frame(harness) -> None:
    h = harness({"robot": "pendulum", "disturbance.link": "rod", "disturbance.force": [0.0, 0.0, 10.0],
                 "disturbance.point": [0.0, 0.0, -2.0], "disturbance.frame": "link", "disturbance.start_s": 0.002,
                 "disturbance.end_s": 0.004, "initial_position": [math.pi / 2]},
                lambda k, s: command(s.header.stamp, [0.0], ["joint1"]))
    h.states_until(6)
    assert wait_for(lambda: len(h.driver.wrenches) >= 5)
    fz = {rosutil.stamp_ns(m.header.stamp): (m.header.frame_id, m.wrench.force.x, m.wrench.force.z)
          for m in h.driver.wrenches[:5]}
    # rod along +x at q = pi/2: the link-frame +z force (along the rod, towards the joint) is world -x;
    # by t = 2 ms gravity has turned the rod by 0.5 (3 g / 2 l) t^2 ~ 1.5e-5 rad, hence 1e-6 N
    assert fz[2_000_000][0] == "rod" and fz[2_000_000][1] == pytest.approx(-10.0, abs=1e-6)
    assert fz[1_000_000][0] == "" and fz[4_000_000][0] == ""


def test_parameters_mean_what_they_say_at_run_time(harness) -> None:
    """Read-only parameters refuse a change; dynamic ones are validated like at start-up and then applied."""
    h = harness({"robot": "planar_2r"}, lambda k, s: command(s.header.stamp, [0.0, 0.0]))
    h.states_until(2)
    res = h.sim.set_parameters([Parameter("rate_hz", value=500.0)])[0]
    assert not res.successful and h.sim.p.rate_hz == 1000.0
    res = h.sim.set_parameters([Parameter("safe_behaviour", value="bogus")])[0]
    assert not res.successful and "safe_behaviour" in res.reason and h.sim.p.safe_behaviour == "hold"
    res = h.sim.set_parameters([Parameter("hold_kp", value=-1.0)])[0]
    assert not res.successful and h.sim.sim.safety.hold_kp == 200.0
    res = h.sim.set_parameters([Parameter("safe_behaviour", value="brake"), Parameter("brake_damping", value=3.0)])
    assert all(r.successful for r in res)
    assert h.sim.p.safe_behaviour == "brake" and h.sim.sim.safety.brake_damping == 3.0
