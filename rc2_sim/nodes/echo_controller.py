"""Minimal echo controller for ``rc2 bench sim``: answers every /joint_states with zero effort, same stamp.

It is the cheapest lockstep partner rclpy allows (no executor: states are taken from its own wait
set), so that the bench measures the simulator node and the DDS round trip, not a control law.
When a state stamped at or after ``--until`` seconds arrives it prints one JSON line
``{"states": N, "steps": K, "wall_s": W, "steps_per_s": K / W}`` (N distinct stamps; measured between the first and
the last state it answered) and exits.

Usage: ``python -m rc2_sim.nodes.echo_controller --until 3.0 [--ros-args ...]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rc2_core import rosutil


class EchoController(Node):
    def __init__(self, until_s: float) -> None:
        super().__init__("echo_controller")
        self.until_ns = round(until_s * 1e9)
        self.pub = self.create_publisher(JointState, "joint_commands", rosutil.STATE_QOS)
        # no executor: the loop in main() takes states from its own wait set (cheapest round trip)
        self.sub = self.create_subscription(JointState, "joint_states", self.on_state, rosutil.STATE_QOS)
        self.cmd = JointState()
        self.n = 0
        self.first: tuple[float, int] | None = None
        self.last: tuple[float, int] | None = None
        self.done = False

    def on_state(self, msg: JointState) -> None:
        if len(self.cmd.name) != len(msg.name):
            self.cmd.name = list(msg.name)
            self.cmd.effort = [0.0] * len(msg.name)
            self.cmd.velocity = [0.0] * len(msg.name)
        self.cmd.header.stamp = msg.header.stamp
        self.pub.publish(self.cmd)
        now, ns = time.perf_counter(), rosutil.stamp_ns(msg.header.stamp)
        if self.first is None:
            self.first = (now, ns)
        if self.last is None or ns > self.last[1]:  # a repeated state (start-up handshake) is not a step
            self.last = (now, ns)
            self.n += 1
        if ns >= self.until_ns:
            self.done = True

    def result(self) -> dict[str, float]:
        if self.first is None or self.last is None:
            return {"states": 0, "steps": 0, "wall_s": 0.0, "steps_per_s": 0.0}
        steps = round((self.last[1] - self.first[1]) / max(1, self._dt_ns()))
        wall = self.last[0] - self.first[0]
        return {"states": self.n, "steps": steps, "wall_s": wall, "steps_per_s": steps / wall if wall > 0 else 0.0}

    def _dt_ns(self) -> int:
        assert self.first is not None and self.last is not None
        return (self.last[1] - self.first[1]) // max(1, self.n - 1)


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="echo_controller", description=__doc__.splitlines()[0])
    ap.add_argument("--until", type=float, required=True, help="stop at the state stamped at this sim time [s]")
    ap.add_argument("--timeout", type=float, default=120.0, help="give up after this wall time [s]")
    ns, ros_args = ap.parse_known_args(args)
    rclpy.init(args=["echo_controller", *ros_args])
    node = EchoController(ns.until)
    sub = node.sub
    wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
    deadline = time.monotonic() + ns.timeout
    status = 0
    try:
        while not node.done and time.monotonic() < deadline and node.context.ok():
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                node.on_state(taken[0])
                continue
            wait_set.clear_entities()
            with sub.handle:
                wait_set.add_subscription(sub.handle)
                wait_set.wait(100_000_000)  # 0.1 s, then check the deadline and the context
        status = 0 if node.done else 1
    except (KeyboardInterrupt, ExternalShutdownException):
        status = 1
    finally:
        sys.stdout.write(json.dumps(node.result()) + "\n")
        sys.stdout.flush()
        node.destroy_node()  # type: ignore[no-untyped-call]
        rclpy.try_shutdown()  # type: ignore[attr-defined]
    return status


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
