"""``rc2 bench lockstep``: the lockstep step rate against its bound, measured in one run.

1. **Bound**: a JointState ping-pong between two processes over DDS (same QoS as /joint_states and
   /joint_commands: ``rosutil.STATE_QOS``). Process A publishes ``bench/ping`` stamped k and waits
   for ``bench/pong`` with stamp k from process B before sending k+1: the raw round-trip rate,
   which no lockstep sim + controller pair can beat (each sim step is one such round trip plus
   physics and control).
2. **Lockstep**: ``rc2 launch planar_2r_gravity_compensation`` (sim + controller, no bag) at
   1 kHz; steps/s = real-time factor since the first /clock x rate.
3. **Start-up**: wall time from starting ``rc2 launch`` to its "graph ready" line for a 3-node
   scenario (sim + controller + recorder).

The last line printed is JSON: ``{"bound_round_trips_per_s", "lockstep_steps_per_s", "ratio",
"launch_to_graph_ready_s"}``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
LOCKSTEP_SCENARIO = "planar_2r_gravity_compensation"
RATE_HZ = 1000.0


def _env(domain_id: int | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    if domain_id is None:
        env.pop("ROS_DOMAIN_ID", None)
    else:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    return env


# --- 1. ping-pong ---------------------------------------------------------------------------------


def echo_main() -> int:
    """Process B: answer every bench/ping with a bench/pong carrying the same stamp."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from rc2_core.rosutil import STATE_QOS

    rclpy.init()
    node = Node("bench_echo")
    pub = node.create_publisher(JointState, "bench/pong", STATE_QOS)
    node.create_subscription(JointState, "bench/ping", pub.publish, STATE_QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]
    return 0


def ping_pong(n_round_trips: int, timeout_s: float) -> float:
    """Round trips per second between this process and an echo process (fresh ROS domain)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from rc2_bringup.launch import allocate_domain_id
    from rc2_core.rosutil import STATE_QOS, s_to_stamp, stamp_ns

    domain, fd = allocate_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    echo = subprocess.Popen([sys.executable, "-m", "rc2_bringup.benchmarks.lockstep", "_echo"], env=_env(domain),
                            cwd=ROOT, start_new_session=True)
    rclpy.init()
    node = Node("bench_ping")
    got = threading.Event()
    answered: list[int] = []

    def on_pong(msg: Any) -> None:
        answered.append(stamp_ns(msg.header.stamp))
        got.set()

    pub = node.create_publisher(JointState, "bench/ping", STATE_QOS)
    node.create_subscription(JointState, "bench/pong", on_pong, STATE_QOS)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    msg = JointState(name=["joint1", "joint2"], position=[0.0, 0.0], velocity=[0.0, 0.0], effort=[0.0, 0.0])
    try:
        deadline = time.monotonic() + timeout_s
        while (pub.get_subscription_count() < 1 or node.count_publishers("bench/pong") < 1) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        # one warm-up exchange until the echo answers (matching completes on both sides)
        k = 0
        while not answered and time.monotonic() < deadline:
            msg.header.stamp = s_to_stamp(0.0)
            pub.publish(msg)
            ex.spin_once(timeout_sec=0.1)
        if not answered:
            raise RuntimeError("the echo process never answered")
        answered.clear()
        t0 = time.perf_counter()
        for k in range(1, n_round_trips + 1):
            want = round(k * 1e6)
            msg.header.stamp = s_to_stamp(want * 1e-9)
            pub.publish(msg)
            while not (answered and answered[-1] == want):
                ex.spin_once(timeout_sec=1.0)
                if time.monotonic() > deadline:
                    raise RuntimeError(f"ping-pong timed out after {k} round trips")
        return n_round_trips / (time.perf_counter() - t0)
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]
        echo.terminate()
        try:
            echo.wait(10)
        except subprocess.TimeoutExpired:
            echo.kill()
            echo.wait(5)
        os.close(fd)


# --- 2 and 3: through rc2 launch --------------------------------------------------------------------


def run_launch(args: list[str], timeout_s: float) -> tuple[int, str, float | None]:
    """Run ``rc2 launch ARGS``; (status, output, wall seconds from start to the 'graph ready' line)."""
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "rc2_bringup.cli", "launch", *args], cwd=ROOT, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    ready_s: float | None = None
    assert proc.stdout is not None
    timer = threading.Timer(timeout_s, proc.terminate)
    timer.start()
    try:
        for line in proc.stdout:
            lines.append(line)
            if ready_s is None and line.startswith("[launch] graph ready"):
                ready_s = time.monotonic() - t0
        code = proc.wait()
    finally:
        timer.cancel()
    return code, "".join(lines), ready_s


def lockstep_rate(duration_s: float, timeout_s: float) -> float:
    code, out, _ = run_launch([LOCKSTEP_SCENARIO, "--no-record", "--duration", str(duration_s),
                               "--set", f"sim.rate_hz={RATE_HZ}"], timeout_s)
    m = re.search(r"duration reached: .*, ([\d.]+)x real time since the first /clock", out)
    if code != 0 or m is None:
        raise RuntimeError(f"lockstep run failed (status {code}):\n{out}")
    return float(m.group(1)) * RATE_HZ


def graph_ready_time(timeout_s: float) -> float:
    tmp = Path(tempfile.mkdtemp(prefix="rc2-bench-"))
    try:
        code, out, ready_s = run_launch([LOCKSTEP_SCENARIO, "--record", str(tmp / "bag"), "--duration", "0.5"],
                                        timeout_s)
        if code != 0 or ready_s is None:
            raise RuntimeError(f"3-node run failed (status {code}):\n{out}")
        return ready_s
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    args_in = list(sys.argv[1:] if argv is None else argv)
    if args_in[:1] == ["_echo"]:
        return echo_main()
    ap = argparse.ArgumentParser(prog="rc2 bench lockstep", description=__doc__.split("\n\n")[0])
    ap.add_argument("--round-trips", type=int, default=3000, help="ping-pong round trips (default %(default)s)")
    ap.add_argument("--duration", type=float, default=3.0, help="lockstep run length [sim s] (default %(default)s)")
    ap.add_argument("--timeout", type=float, default=300.0, help="wall limit per measurement [s]")
    args = ap.parse_args(args_in)
    bound = ping_pong(args.round_trips, args.timeout)
    print(f"ping-pong bound: {bound:.0f} round trips/s ({args.round_trips} JointState round trips, 2 processes)")
    steps = lockstep_rate(args.duration, args.timeout)
    print(f"lockstep sim + controller: {steps:.0f} steps/s ({LOCKSTEP_SCENARIO}, {RATE_HZ:g} Hz, {args.duration:g} s)")
    ready = graph_ready_time(args.timeout)
    print(f"rc2 launch to graph ready (sim + controller + recorder): {ready:.2f} s")
    result = {"bound_round_trips_per_s": round(bound, 1), "lockstep_steps_per_s": round(steps, 1),
              "ratio": round(steps / bound, 3), "launch_to_graph_ready_s": round(ready, 2)}
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
