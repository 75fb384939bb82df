"""A stand-in node for the launcher's lifecycle tests: publishes /clock, crashes, ignores signals.

Parameters (all optional): ``publish_clock`` (bool), ``clock_speed`` (sim seconds per wall second),
``clock_period_s`` (wall), ``crash_after_s`` (wall seconds after start; < 0 never), ``crash_code``,
``ignore_sigint``, ``ignore_sigterm``, ``stop_code`` (exit status after a handled SIGINT/SIGTERM),
``grandchild`` (start a ``sleep`` child in the same process group), ``pid_file`` (append own pid).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock


def main(argv: list[str] | None = None) -> int:
    stop: list[int] = []
    early: list[int] = []  # signals received before the parameters (ignore_*) are known
    p: dict[str, object] = {}

    def on_signal(signum: int, _frame: object) -> None:
        if not p:
            early.append(signum)
            return
        print(f"got {signal.Signals(signum).name}" + (" (ignored)" if (
            signum == signal.SIGINT and p["ignore_sigint"]) or (signum == signal.SIGTERM and p["ignore_sigterm"])
            else ""), flush=True)
        if not ((signum == signal.SIGINT and p["ignore_sigint"]) or (signum == signal.SIGTERM and p["ignore_sigterm"])):
            stop.append(signum)

    # handlers first: a signal that arrives while rclpy is still starting must not raise
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("fake_node")
    p.update({name: node.declare_parameter(name, default).value for name, default in (
        ("robot", ""), ("publish_clock", False), ("clock_speed", 1.0), ("clock_period_s", 0.01),
        ("crash_after_s", -1.0), ("crash_code", 3), ("ignore_sigint", False), ("ignore_sigterm", False),
        ("stop_code", 0), ("grandchild", False), ("pid_file", ""))})
    for signum in early:  # judged now that the ignore_* parameters are known
        on_signal(signum, None)
    if stop:  # stopped while starting
        return int(p["stop_code"])
    if p["pid_file"]:
        with open(p["pid_file"], "a") as f:
            f.write(f"{__import__('os').getpid()}\n")
    child = subprocess.Popen(["sleep", "600"]) if p["grandchild"] else None
    if child is not None:
        print(f"grandchild pid {child.pid}", flush=True)
    pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    print(f"fake node {node.get_fully_qualified_name()} up: robot={p['robot']} clock_speed={p['clock_speed']}",
          flush=True)
    t0 = time.monotonic()
    last = -1e9
    while not stop:
        now = time.monotonic() - t0
        if 0 <= p["crash_after_s"] <= now:
            print(f"crashing with code {p['crash_code']}", flush=True)
            sys.stdout.flush()
            import os
            os._exit(int(p["crash_code"]))
        if p["publish_clock"] and now - last >= p["clock_period_s"]:
            last = now
            msg = Clock()
            ns = round(now * p["clock_speed"] * 1e9)
            msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
            pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.005)
    print("stopping", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return int(p["stop_code"])


if __name__ == "__main__":
    sys.exit(main(sys.argv))
