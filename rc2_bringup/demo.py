"""``rc2 demo --out DIR`` (what ``make demo`` runs): one scenario, its bag and PNG plots in DIR.

By default the planar_2r free swing of 001 Task 1.2 (released at rest from q = (0, 0), viscous
friction 0.1): it runs through ``rc2 launch`` (sim + controller + recorder as processes, lockstep),
then plots from the bag the joint positions against time (with the hanging pose q1 = -pi/2) and
the kinetic, potential and total energy from RobotModel (non-increasing under friction).

    DIR/bag/                  the rosbag2 bag (rc2 bag info DIR/bag)
    DIR/joint_positions.png   q1, q2 [rad] against t [s]
    DIR/energy.png            T, U, T + U [J] against t [s]
    DIR/joint_torques.png     applied torques [N m] against t [s]

References: 001_2ecc37e68e51603c.txt Task 1.2 (free swing) and Task 1.3 (gravity compensation).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIO = "planar_2r_free_swing"
OUTPUTS = ("bag", "joint_positions.png", "energy.png", "joint_torques.png")


def make_plots(bag_dir: Path, out: Path, robot: str, title: str) -> list[Path]:
    """Write the PNG plots of a run; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rc2_bringup import bagio
    from rc2_control.model import RobotModel

    with bagio.open_bag(bag_dir) as bag:
        js = bag.joint_states()
    model = RobotModel.from_robot(robot)
    kinetic = np.array([model.kinetic_energy(q, qd) for q, qd in zip(js.position, js.velocity)])
    potential = np.array([model.potential_energy(q) for q in js.position])
    paths: list[Path] = []

    def finish(fig: Any, ax: Any, path: Path) -> Path:
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        return path

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, name in enumerate(js.names):
        ax.plot(js.t, js.position[:, i], label=f"{name} (q{i + 1})")
    if robot.startswith("planar"):
        ax.axhline(-math.pi / 2, color="grey", ls="--", lw=0.8, label="hanging: q1 = -pi/2")
    ax.set(xlabel="t [s]", ylabel="joint position [rad]", title=f"{title}: joint positions")
    paths.append(finish(fig, ax, out / "joint_positions.png"))

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(js.t, kinetic, label="kinetic T")
    ax.plot(js.t, potential, label="potential U")
    ax.plot(js.t, kinetic + potential, "k", lw=1.5, label="total T + U")
    ax.set(xlabel="t [s]", ylabel="energy [J]", title=f"{title}: energy (RobotModel)")
    paths.append(finish(fig, ax, out / "energy.png"))

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, name in enumerate(js.names):
        ax.plot(js.t, js.effort[:, i], label=name)
    ax.set(xlabel="t [s]", ylabel="applied torque [N m]", title=f"{title}: applied torques")
    paths.append(finish(fig, ax, out / "joint_torques.png"))
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 demo",
                                 description="Run a demo scenario; leave its bag and PNG plots in DIR.")
    ap.add_argument("--out", default="out/demo", help="output directory (default %(default)s)")
    ap.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario name or path (default %(default)s)")
    ap.add_argument("--duration", type=float, default=10.0, help="sim seconds (default %(default)s)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NODE.PARAM=VALUE",
                    help="parameter override passed to rc2 launch; repeatable")
    args = ap.parse_args(argv)

    from rc2_bringup.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(args.scenario)
    except ScenarioError as exc:
        sys.stderr.write(f"rc2 demo: error: {exc}\n")
        return 2
    out = Path(args.out).absolute()
    out.mkdir(parents=True, exist_ok=True)
    for name in OUTPUTS:  # only what a previous demo left here
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
    bag_dir = out / "bag"
    cmd = [sys.executable, "-m", "rc2_bringup.cli", "launch", sc.path, "--record", str(bag_dir),
           "--duration", str(args.duration)]
    for s in args.sets:
        cmd += ["--set", s]
    print(f"rc2 demo: {sc.name} for {args.duration:g} s: {' '.join(cmd[2:])}", flush=True)
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    code = subprocess.call(cmd, env=env)
    if code != 0:
        sys.stderr.write(f"rc2 demo: the run failed (rc2 launch exit status {code})\n")
        return code
    plots = make_plots(bag_dir, out, sc.robot, sc.name)
    print(f"rc2 demo: bag in {bag_dir}")
    for p in plots:
        print(f"rc2 demo: plot {p}")
    print(f"rc2 demo: everything is in {out}")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
