"""``rc2 bench lockstep``: the lockstep step rate against its bound, measured in one run.

1. **Bound**: a JointState ping-pong between two processes over DDS (same QoS as /joint_states and
   /joint_commands: ``rosutil.STATE_QOS``). Process A publishes ``bench/ping`` stamped k and waits
   for ``bench/pong`` with stamp k from process B before sending k+1: the raw round-trip rate of
   two rclpy processes, against which a lockstep sim + controller pair is measured (each sim step is
   one such round trip plus physics and control).
2. **Lockstep**: ``rc2 launch planar_2r_gravity_compensation`` and ``iiwa7_gravity_compensation``
   (sim + controller, no bag) at 1 kHz; steps/s = real-time factor since the first /clock x rate.
3. **Per-step breakdown**: the simulator's and the controller's own work per step, timed in this
   process on the same nodes (physics step; state + wrench + clock publishing; the controller's
   answer to one state: law, clamp, command and reference publishing; deserialising one state);
   the rest of the measured step period is transport and wake-ups (DDS, the two processes' waits).
4. **Start-up**: wall time from starting ``rc2 launch`` to its "graph ready" line for a 3-node
   scenario (sim + controller + recorder).

The last line printed is JSON: ``{"bound_round_trips_per_s", "lockstep_steps_per_s": {robot: ...},
"ratio": {robot: ...}, "breakdown_us": {robot: {...}}, "launch_to_graph_ready_s"}``.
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
#: robot -> its lockstep scenario (sim + controller, gravity compensation)
SCENARIOS = {"planar_2r": "planar_2r_gravity_compensation", "iiwa7": "iiwa7_gravity_compensation"}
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


def lockstep_rate(duration_s: float, timeout_s: float, scenario: str = LOCKSTEP_SCENARIO) -> float:
    code, out, _ = run_launch([scenario, "--no-record", "--duration", str(duration_s),
                               "--set", f"sim.rate_hz={RATE_HZ}"], timeout_s)
    m = re.search(r"duration reached: .*, real-time factor ([\d.]+)", out)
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


# --- per-step breakdown (in this process, same nodes) -----------------------------------------------


def _median_us(fn: Any, reps: int) -> float:
    """Median over 5 batches of ``reps`` calls of ``fn(i)``, microseconds per call."""
    batches = []
    i = 0
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn(i)
            i += 1
        batches.append((time.perf_counter() - t0) / reps * 1e6)
    return sorted(batches)[2]


def breakdown(robot: str, reps: int) -> dict[str, float]:
    """Per-step costs [us] of the simulator's and the controller's own work (no reader on their topics)."""
    import numpy as np
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    from rc2_bringup.launch import allocate_domain_id
    from rc2_control.nodes.controller_node import ControllerNode
    from rc2_core import rosutil
    from rc2_sim.nodes.sim_node import SimNode

    domain, fd = allocate_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    rclpy.init()
    sim = ctrl = None
    try:
        sim = SimNode(parameter_overrides=[Parameter("robot", value=robot), Parameter("rate_hz", value=RATE_HZ)])
        ctrl = ControllerNode(parameter_overrides=[Parameter("robot", value=robot),
                                                   Parameter("law", value="gravity_compensation")])
        n = sim.n
        q0 = np.array(sim.sim.q, dtype=float)
        u = np.asarray(ctrl.model.gravity(q0), dtype=float)
        res = sim.sim.step(u, None)
        out: dict[str, float] = {}
        out["sim_physics_step"] = _median_us(lambda i: sim.sim.step(u, None), reps)
        effort = np.zeros(n)

        def sim_publish(i: int) -> None:
            sim.publish_state(effort)
            sim.publish_wrench(sim.sim.t, res)
            if i % sim.clock_every == 0:
                sim.publish_clock()

        out["sim_publish"] = _median_us(sim_publish, reps)
        msg = JointState(name=list(sim.sim.joint_names), position=q0.tolist(), velocity=[0.0] * n,
                         effort=[0.0] * n)
        blob = serialize_message(msg)
        out["state_deserialise"] = _median_us(lambda i: deserialize_message(blob, JointState), reps)

        def answer(i: int) -> None:
            msg.header.stamp = rosutil.stamp_ns_to_msg((i + 1) * 1_000_000)
            ctrl.on_state(msg)

        out["controller_answer"] = _median_us(answer, reps)
        return out
    finally:
        for node in (sim, ctrl):
            if node is not None:
                close = getattr(node, "close", None)
                if callable(close):
                    close()
                node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]
        os.close(fd)


def main(argv: list[str] | None = None) -> int:
    args_in = list(sys.argv[1:] if argv is None else argv)
    if args_in[:1] == ["_echo"]:
        return echo_main()
    ap = argparse.ArgumentParser(prog="rc2 bench lockstep", description=__doc__.split("\n\n")[0])
    ap.add_argument("--round-trips", type=int, default=3000, help="ping-pong round trips (default %(default)s)")
    ap.add_argument("--duration", type=float, default=3.0, help="lockstep run length [sim s] (default %(default)s)")
    ap.add_argument("--timeout", type=float, default=300.0, help="wall limit per measurement [s]")
    ap.add_argument("--robots", default=",".join(SCENARIOS), help="comma-separated robots (default %(default)s)")
    ap.add_argument("--reps", type=int, default=300, help="calls per batch in the breakdown (default %(default)s)")
    args = ap.parse_args(args_in)
    robots = [r for r in args.robots.split(",") if r]
    unknown = [r for r in robots if r not in SCENARIOS]
    if unknown:
        ap.error(f"unknown robots {unknown} (known: {sorted(SCENARIOS)})")
    # the bound is measured before and after the lockstep runs (the machine's load drifts): their mean
    bound_before = ping_pong(args.round_trips, args.timeout)
    steps: dict[str, float] = {}
    parts: dict[str, dict[str, float]] = {}
    for robot in robots:
        steps[robot] = lockstep_rate(args.duration, args.timeout, SCENARIOS[robot])
    bound_after = ping_pong(args.round_trips, args.timeout)
    bound = 0.5 * (bound_before + bound_after)
    print(f"ping-pong bound: {bound:.0f} round trips/s (mean of {bound_before:.0f} before and {bound_after:.0f} "
          f"after the lockstep runs; {args.round_trips} JointState round trips, 2 processes)")
    for robot in robots:
        print(f"lockstep sim + controller, {robot}: {steps[robot]:.0f} steps/s = {steps[robot] / bound:.3f} of the "
              f"bound ({SCENARIOS[robot]}, {RATE_HZ:g} Hz, {args.duration:g} s)")
    for robot in robots:
        b = breakdown(robot, args.reps)
        period = 1e6 / steps[robot]
        own = b["sim_physics_step"] + b["sim_publish"] + b["controller_answer"] + b["state_deserialise"]
        b["step_period"] = period
        b["transport_and_waits"] = period - own
        b["bound_round_trip"] = 1e6 / bound
        parts[robot] = {k: round(v, 1) for k, v in b.items()}
        print(f"per-step breakdown, {robot} [us, % of the {period:.0f} us step]:")
        for key in ("sim_physics_step", "sim_publish", "state_deserialise", "controller_answer",
                    "transport_and_waits"):
            print(f"  {key:22s} {b[key]:8.1f}  {100 * b[key] / period:5.1f} %")
        print(f"  {'(bound round trip)':22s} {b['bound_round_trip']:8.1f}")
    ready = graph_ready_time(args.timeout)
    print(f"rc2 launch to graph ready (sim + controller + recorder): {ready:.2f} s")
    result = {"bound_round_trips_per_s": round(bound, 1),
              "lockstep_steps_per_s": {r: round(v, 1) for r, v in steps.items()},
              "ratio": {r: round(v / bound, 3) for r, v in steps.items()},
              "breakdown_us": parts, "launch_to_graph_ready_s": round(ready, 2)}
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
