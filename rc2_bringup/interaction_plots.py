"""PNG plots of an interaction-control bag: tip position error, tip velocity and contact force.

``python -m rc2_bringup.interaction_plots BAG_DIR OUT_DIR [--desired X Y Z] [--frame-rpy R P Y]
[--velocity VX VY VZ]`` writes, from ``controller/ee_pose`` and ``ground_truth/contact``:

- ``tip_position_error.png``: r - r_d per axis [m] against sim time (r_d = ``--desired``, default
  the first recorded tip position);
- ``tip_velocity_error.png``: ṙ - v_d per axis [m/s] (ṙ by differences of the recorded poses, v_d =
  ``--velocity``, default zero);
- ``contact_force.png``: the force the environment exerts on the robot per axis [N] and its norm.

Components are in the world frame, or in the frame ``--frame-rpy`` (e.g. a contact frame, as in
003 Fig. S9.2 bottom: axes labelled x_c, y_c, z_c). Axes that stay zero throughout (the planar
arms' y) are left out.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rc2_bringup import bagio

OUTPUTS = ("tip_position_error.png", "tip_velocity_error.png", "contact_force.png")


def _stamp(m: Any) -> float:
    return float(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)


def interaction_series(bag: Any) -> dict[str, np.ndarray]:
    """t_pose, r (K, 3) of controller/ee_pose; t_force, force (K, 3) of ground_truth/contact (world)."""
    poses = [m for _ns, m in bag.messages("/controller/ee_pose")]
    contacts = [m for _ns, m in bag.messages("/ground_truth/contact")]
    return {
        "t_pose": np.array([_stamp(m) for m in poses]),
        "r": np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in poses]).reshape(-1, 3),
        "t_force": np.array([_stamp(m) for m in contacts]),
        "force": np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
                           for m in contacts]).reshape(-1, 3),
    }


def plot_interaction(bag_dir: str | Path, out_dir: str | Path, desired: Sequence[float] | None = None,
                     frame_rpy: Sequence[float] | None = None,
                     velocity: Sequence[float] | None = None) -> tuple[list[Path], dict[str, np.ndarray]]:
    """Write the three PNGs of the module docstring; returns (paths, plotted series in the plot frame)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rc2_control.interaction import rpy_matrix

    with bagio.open_bag(bag_dir) as bag:
        topics = bag.topics
        for topic in ("/controller/ee_pose", "/ground_truth/contact"):
            if topic not in topics:
                raise ValueError(f"{bag_dir}: no {topic} recorded (record it in the scenario's 'record:' list)")
        s = interaction_series(bag)
    if len(s["r"]) < 2:
        raise ValueError(f"{bag_dir}: fewer than two poses on /controller/ee_pose")
    R = np.eye(3) if frame_rpy is None else rpy_matrix(tuple(float(v) for v in frame_rpy))
    labels = ("x", "y", "z") if frame_rpy is None else ("x_c", "y_c", "z_c")
    r_d = s["r"][0] if desired is None else np.asarray(desired, dtype=float)
    v_d = np.zeros(3) if velocity is None else np.asarray(velocity, dtype=float)
    if r_d.shape != (3,) or v_d.shape != (3,):
        raise ValueError("--desired and --velocity need 3 values (x y z, world)")
    t = s["t_pose"]
    err = (s["r"] - r_d) @ R
    v = np.diff(s["r"], axis=0) / np.diff(t)[:, None]
    verr = (v - v_d) @ R
    force = s["force"] @ R
    # the axes that move at all (the planar arms' world y never does)
    moving = [i for i in range(3) if np.ptp(s["r"] @ R[:, i]) > 1e-12 or np.abs(force[:, i]).max() > 1e-9]
    moving = moving or [0, 1, 2]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, tt, data, ylabel, title in (
            (OUTPUTS[0], t, err, "r - r_d [m]", "tip position error"),
            (OUTPUTS[1], t[1:], verr, "ṙ - v_d [m/s]", "tip velocity error"),
            (OUTPUTS[2], s["t_force"], force, "F_r [N]", "contact force on the robot")):
        fig, ax = plt.subplots(figsize=(6.4, 3.4))
        for i in moving:
            ax.plot(tt, data[:, i], linewidth=1.2, label=labels[i])
        if fname == OUTPUTS[2]:
            ax.plot(tt, np.linalg.norm(data, axis=1), "k--", linewidth=0.8, label="|F_r|")
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        path = out / fname
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(path)
    return paths, {"t": t, "error": err, "velocity_error": verr, "t_force": s["t_force"], "force": force}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rc2_bringup.interaction_plots", description=__doc__.splitlines()[0])
    ap.add_argument("bag", help="bag directory")
    ap.add_argument("out", help="output directory for the PNGs")
    ap.add_argument("--desired", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                    help="desired tip position r_d, world [m] (default: the first recorded)")
    ap.add_argument("--velocity", type=float, nargs=3, default=None, metavar=("VX", "VY", "VZ"),
                    help="desired tip velocity v_d, world [m/s] (default: zero)")
    ap.add_argument("--frame-rpy", type=float, nargs=3, default=None, metavar=("R", "P", "Y"),
                    help="plot components in this frame (e.g. the contact frame) [rad]")
    args = ap.parse_args(argv)
    try:
        paths, _ = plot_interaction(args.bag, args.out, args.desired, args.frame_rpy, args.velocity)
    except (ValueError, OSError, bagio.BagError) as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    for p in paths:
        sys.stdout.write(f"{p}\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
