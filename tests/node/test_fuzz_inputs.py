"""Every subscribed topic of every node survives the whole value range (docs/architecture.md, Bad input).

For each node (sim, controller, collision_detector, trajectory_planner) in a private context, a fuzzer
publishes seeded random messages of each subscribed topic's type: floats from NaN, ±inf, ±1e308, 2e154,
subnormals and ordinary values; integers at their type's limits; strings empty, ordinary or 1 MB long;
sequences empty, short or 100 000 long. Afterwards the node must still answer a valid input as before:
a node never crashes on a message, never applies a bad one.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from rc2_control.nodes.collision_detector_node import CollisionDetectorNode
from rc2_control.nodes.controller_node import ControllerNode
from rc2_core import rosutil
from rc2_planning.nodes.planner_node import PlannerNode
from rc2_sim.nodes.sim_node import SimNode, spin
from tests.support import PrivateRos, domain_id, use_domain, waiter

DOMAIN = domain_id(60)
use_domain(DOMAIN)
WAIT_S = 15.0  # discovery and replies on a loaded 2-core machine
wait_for = waiter(WAIT_S)
MESSAGES_PER_TOPIC = 12  # every kind of value appears in every field many times over, in a few seconds per node
SEED = 20261215

EVIL_FLOATS = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 2.0e154, 5e-324, -5e-324, 0.0, -0.0]
SEQ_LENGTHS = [0, 1, 2, 3, 7, 100_000]
STRINGS = ["", "joint1", "joint2", "x" * 1_000_000, "bad/\x7fname", "link2"]
INT_LIMITS = {"int8": (-128, 127), "uint8": (0, 255), "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1),
              "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1), "int64": (-2**63, 2**63 - 1),
              "uint64": (0, 2**64 - 1), "octet": (0, 255), "byte": (0, 255), "char": (0, 255)}


def _float(rng: np.random.Generator) -> float:
    return float(rng.choice(EVIL_FLOATS)) if rng.random() < 0.7 else float(rng.normal(0.0, 10.0))


def _scalar(kind: str, rng: np.random.Generator) -> Any:
    if kind in ("double", "float"):
        v = _float(rng)
        return v if kind == "double" or not np.isfinite(v) or abs(v) < 3e38 else float("inf")
    if kind in INT_LIMITS:
        lo, hi = INT_LIMITS[kind]
        return int(rng.choice([lo, hi, 0, 1])) if rng.random() < 0.7 else int(rng.integers(0, 100))
    if kind == "boolean":
        return bool(rng.random() < 0.5)
    if kind.startswith("string") or kind.startswith("wstring"):
        return str(rng.choice(STRINGS))
    raise KeyError(kind)


def fuzz(cls: type, rng: np.random.Generator) -> Any:
    """A message of ``cls`` with every field drawn from the evil values (nested messages recursively)."""
    msg = cls()
    for name, kind in cls.get_fields_and_field_types().items():
        base, seq = kind, None
        if kind.startswith("sequence<"):
            base, seq = kind[len("sequence<"):-1].split(",")[0], int(rng.choice(SEQ_LENGTHS))
        elif kind.endswith("]") and "[" in kind:
            base, seq = kind[:kind.index("[")], int(kind[kind.index("[") + 1:-1])
        sub = None
        if "/" in base:
            pkg, typ = base.split("/")
            sub = getattr(__import__(f"{pkg}.msg", fromlist=[typ]), typ)
        if seq is None:
            value = fuzz(sub, rng) if sub is not None else _scalar(base, rng)
        elif sub is not None:
            value = [fuzz(sub, rng) for _ in range(min(seq, 3))]
        elif base in ("double", "float") and seq > 10:
            value = np.asarray(rng.choice(EVIL_FLOATS, size=seq), dtype=np.float64 if base == "double" else np.float32)
        elif base in ("double", "float"):
            value = [_scalar(base, rng) for _ in range(seq)]
        elif base.startswith("string"):
            value = [str(rng.choice(STRINGS)) for _ in range(min(seq, 5))]
        elif base in ("uint8", "octet", "byte", "char") and seq > 10:
            value = bytes(rng.integers(0, 256, size=seq, dtype=np.uint8))
        else:
            value = [_scalar(base, rng) for _ in range(min(seq, 50))]
        try:
            setattr(msg, name, value)
        except (AssertionError, TypeError, ValueError):
            pass  # a value the message class refuses to hold cannot be published: not a fuzz case
    return msg


def fuzz_subscriptions(fuzzer: Node, target: Node, rng: np.random.Generator) -> list[str]:
    """Publish fuzz on every topic ``target`` subscribes (its own topics, not the parameter events)."""
    topics = []
    for sub in target.subscriptions:
        if sub.topic_name in ("/parameter_events", "/clock"):
            continue
        pub = fuzzer.create_publisher(sub.msg_type, sub.topic_name, sub.qos_profile)  # what it accepts
        assert wait_for(lambda pub=pub: pub.get_subscription_count() >= 1), sub.topic_name
        for _ in range(MESSAGES_PER_TOPIC):
            pub.publish(fuzz(sub.msg_type, rng))
        topics.append(sub.topic_name)
    return topics


class Probe(Node):
    def __init__(self, context: Any) -> None:
        super().__init__("probe", context=context)
        self.states: list[JointState] = []
        self.cmds: list[JointState] = []
        self.residuals: list[JointState] = []
        self.state_pub = self.create_publisher(JointState, "/joint_states", rosutil.STATE_QOS)
        self.cmd_pub = self.create_publisher(JointState, "/joint_commands", rosutil.STATE_QOS)
        self.create_subscription(JointState, "/joint_states", self.states.append, rosutil.STATE_QOS)
        self.create_subscription(JointState, "/joint_commands", self.cmds.append, rosutil.STATE_QOS)
        self.create_subscription(JointState, "/collision/residual", self.residuals.append, rosutil.STATE_QOS)

    def state(self, t: float) -> JointState:
        m = JointState()
        m.header.stamp = rosutil.s_to_stamp(t)
        m.name = ["joint1", "joint2"]
        m.position, m.velocity, m.effort = [0.1, 0.2], [0.0, 0.0], [0.0, 0.0]
        return m


def test_controller_survives_fuzz_on_every_input() -> None:
    def make(ctx: Any) -> Node:
        return ControllerNode(context=ctx, parameter_overrides=[Parameter("law", value="pd_gravity")])

    def answered(p: Probe) -> bool:
        return any(rosutil.stamp_ns(c.header.stamp) == 123_000_000 and np.isfinite(c.effort).all() for c in p.cmds)

    check_survives_fuzz(make, answered, 0.123)


def test_collision_detector_survives_fuzz_on_every_input() -> None:
    def make(ctx: Any) -> Node:
        return CollisionDetectorNode(context=ctx, parameter_overrides=[Parameter("torque_source", value="commanded")])

    def answered(p: Probe) -> bool:
        if not any(rosutil.stamp_ns(r.header.stamp) >= 200_000_000 for r in p.residuals):
            c = p.state(200.0)  # a valid command for the probe state, so the commanded source can answer
            c.header.stamp = rosutil.s_to_stamp(0.2)
            p.cmd_pub.publish(c)
            p.state_pub.publish(p.state(0.2))
        return any(rosutil.stamp_ns(r.header.stamp) == 200_000_000 and np.isfinite(r.effort).all()
                   for r in p.residuals)

    check_survives_fuzz(make, answered, 0.2)


def test_trajectory_planner_survives_fuzz_on_every_input() -> None:
    def make(ctx: Any) -> Node:
        return PlannerNode(context=ctx)

    check_survives_fuzz(make, lambda p: True, 0.0)  # the executor must still be alive (checked there)


def check_survives_fuzz(make: Any, answered: Any, probe_t: float) -> None:
    ros = PrivateRos(DOMAIN)
    try:
        node = ros.add(make(ros.context))
        probe = ros.add(Probe(ros.context))
        fuzzer = ros.add(Node("fuzzer", context=ros.context))
        ros.start()
        topics = fuzz_subscriptions(fuzzer, node, np.random.default_rng(SEED))
        assert topics, "the node subscribes nothing?"
        assert wait_for(lambda: probe.state_pub.get_subscription_count() >= 1)
        probe.state_pub.publish(probe.state(probe_t))
        assert wait_for(lambda: answered(probe)), f"{node.get_name()} stopped answering after fuzz on {topics}"
        assert ros.thread.is_alive(), "the executor died: a callback raised"
    finally:
        ros.close()


def test_simulator_survives_fuzz_on_every_input() -> None:
    """The sim in lockstep: fuzz on joint_commands and sim/external_wrench, then it steps on valid answers."""
    ros = PrivateRos(DOMAIN)
    sim = SimNode(context=ros.context, parameter_overrides=[Parameter("robot", value="planar_2r"),
                                                             Parameter("lockstep_timeout_s", value=0.2),
                                                             # the probe publishes joint_states for the other tests
                                                             Parameter("exclusive", value=False)])
    probe = ros.add(Probe(ros.context))
    fuzzer = ros.add(Node("fuzzer", context=ros.context))
    ros.start()
    thread = threading.Thread(target=spin, args=(sim,), daemon=True)
    stop = threading.Event()

    def answer_valid() -> None:  # a well-behaved controller: answers each state with zero torque
        seen = 0
        while not stop.is_set():
            if len(probe.states) > seen:
                s = probe.states[seen]
                seen += 1
                c = JointState()
                c.header.stamp = s.header.stamp
                c.name, c.effort = ["joint1", "joint2"], [0.0, 0.0]
                probe.cmd_pub.publish(c)
            else:
                stop.wait(0.001)

    answerer = threading.Thread(target=answer_valid, daemon=True)
    try:
        thread.start()
        answerer.start()
        assert wait_for(lambda: len(probe.states) >= 5)
        fuzz_subscriptions(fuzzer, sim, np.random.default_rng(SEED))
        n = len(probe.states)
        assert wait_for(lambda: len(probe.states) >= n + 50), "the sim stopped stepping after fuzz"
        assert thread.is_alive() and ros.thread.is_alive()
        last = probe.states[-1]
        assert np.isfinite(last.position).all() and np.isfinite(last.velocity).all()
        assert np.max(np.abs(last.effort)) <= 100.0 + 1e-9  # never beyond the URDF effort limit
    finally:
        stop.set()
        sim._stop.set()
        thread.join(3.0)
        answerer.join(3.0)
        ros.stop_executor()
        sim.close()
        sim.destroy_node()
        ros.destroy()
    assert not thread.is_alive()
