"""``rc2 bench sim``: pybullet steps/s without ROS vs the sim node in lockstep with an echo controller.

For each fixed-base robot, measured side by side in one run:

- ``pybullet``: bare ``stepSimulation`` with the torques set (the physics engine alone);
- ``core``: :meth:`rc2_sim.physics.Simulation.step` (clamp, faults, friction, wrench report: what
  the node calls each step), no ROS;
- ``node``: the ``sim`` node as a process in lockstep against a minimal echo controller process
  (:mod:`rc2_sim.nodes.echo_controller`, zero torque answered with the state's stamp), steps per
  wall second as seen by the controller;

and the ratios node/core and node/pybullet. The no-ROS figures are the best of ``--repeat`` runs
(the machine is shared: the best run is the least disturbed one). The last line is one JSON object
with every figure.
This module only starts processes: it imports no ROS package itself.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from typing import Any

import numpy as np

from rc2_core.robots import fixed_base_robots, load_robot_spec
from rc2_sim._pybullet import pb
from rc2_sim.physics import Simulation


def bench_pybullet(robot: str, steps: int, dt: float = 1e-3) -> float:
    """Steps per second of bare pybullet (torque set + stepSimulation + joint read), no rc2 code."""
    with Simulation(load_robot_spec(robot).urdf_path, dt=dt) as sim:
        c, body, idx = sim.client, sim.robot, list(sim._idx)
        forces = [0.0] * sim.n
        t0 = time.perf_counter()
        for _ in range(steps):
            pb.setJointMotorControlArray(body, idx, pb.TORQUE_CONTROL, forces=forces, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
            pb.getJointStates(body, idx, physicsClientId=c)
        return steps / (time.perf_counter() - t0)


def bench_core(robot: str, steps: int, dt: float = 1e-3) -> float:
    """Steps per second of :class:`Simulation` ``step`` (the node's physics call), no ROS."""
    with Simulation(load_robot_spec(robot).urdf_path, dt=dt) as sim:
        u = np.zeros(sim.n)
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(u)
        return steps / (time.perf_counter() - t0)


def bench_node(robot: str, sim_s: float, domain: int, timeout_s: float = 120.0) -> dict[str, Any]:
    """Run the sim node and the echo controller as two processes in lockstep for ``sim_s`` of sim time."""
    env = os.environ | {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                        "PYTHONUNBUFFERED": "1"}
    sim = subprocess.Popen(
        [sys.executable, "-m", "rc2_sim.nodes.sim_node", "--ros-args", "-p", f"robot:={robot}",
         "-p", f"max_time_s:={sim_s}", "-p", "expected_subscribers:=1", "-p", "lockstep:=true",
         "--log-level", "warn"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        echo = subprocess.run(
            [sys.executable, "-m", "rc2_sim.nodes.echo_controller", "--until", str(sim_s), "--timeout",
             str(timeout_s)], env=env, capture_output=True, text=True, timeout=timeout_s + 30)
        sim.wait(timeout=30)
    finally:
        if sim.poll() is None:
            sim.terminate()
            sim.wait(10)
    lines = [ln for ln in echo.stdout.splitlines() if ln.startswith("{")]
    if echo.returncode != 0 or not lines:
        err = (sim.stderr.read() if sim.stderr else "")[-2000:]
        raise RuntimeError(f"{robot}: echo controller failed (status {echo.returncode}): {echo.stderr[-2000:]}{err}")
    result: dict[str, Any] = json.loads(lines[-1])
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench sim", description=__doc__.splitlines()[0] if __doc__ else "")
    ap.add_argument("--robots", nargs="*", default=None, help="robots (default: every fixed-base robot)")
    ap.add_argument("--steps", type=int, default=5000, help="steps for the no-ROS measurements")
    ap.add_argument("--repeat", type=int, default=3, help="no-ROS measurements: best of this many runs")
    ap.add_argument("--sim-s", type=float, default=3.0, help="sim seconds of the lockstep node run (1 kHz)")
    args = ap.parse_args(argv)
    robots = args.robots or fixed_base_robots()

    from rc2_bringup.launch import allocate_domain_id  # a fresh ROS_DOMAIN_ID from the orchestrator's pool

    domain, fd = allocate_domain_id()
    rows: list[dict[str, Any]] = []
    try:
        sys.stdout.write(f"rc2 bench sim: 1 kHz physics, ROS_DOMAIN_ID {domain}, {os.cpu_count()} CPUs\n")
        sys.stdout.write(f"{'robot':12s} {'pybullet/s':>11s} {'core/s':>9s} {'node/s':>9s} "
                         f"{'node/core':>10s} {'node/pybullet':>14s}\n")
        for robot in robots:
            raw = max(bench_pybullet(robot, args.steps) for _ in range(max(1, args.repeat)))
            core = max(bench_core(robot, args.steps) for _ in range(max(1, args.repeat)))
            node = bench_node(robot, args.sim_s, domain)
            row = {"robot": robot, "pybullet_steps_per_s": raw, "core_steps_per_s": core,
                   "node_steps_per_s": node["steps_per_s"], "node_steps": node["steps"],
                   "node_over_core": node["steps_per_s"] / core, "node_over_pybullet": node["steps_per_s"] / raw}
            rows.append(row)
            sys.stdout.write(f"{robot:12s} {raw:11.0f} {core:9.0f} {row['node_steps_per_s']:9.0f} "
                             f"{row['node_over_core']:10.3f} {row['node_over_pybullet']:14.3f}\n")
            sys.stdout.flush()
    finally:
        os.close(fd)
    sys.stdout.write(json.dumps({"bench": "sim", "rate_hz": 1000.0, "results": rows}) + "\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
