"""PNG plots of the spatial-arm scenarios: the tool pose against its SE(3) reference (scara_pick_and_place).

``pose_tracking(bag)`` reads ``controller/ee_pose`` (measured tool pose, one per state) and
``/cartesian_trajectory`` (the reference points, time_from_start from the trajectory's start) and
returns both as arrays; ``plot_pose_tracking(bag_dir, out_png)`` draws x, y, z and the yaw about
the world vertical (reference dashed), the via times marked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rc2_bringup import bagio
from rc2_control import orientation as ori

FloatArray = np.ndarray


@dataclass(frozen=True)
class PoseTracking:
    """Measured and reference tool poses: t [s], p (N, 3) [m], R (N, 3, 3); reference likewise."""

    t: FloatArray
    p: FloatArray
    R: FloatArray
    t_ref: FloatArray
    p_ref: FloatArray
    R_ref: FloatArray


def pose_tracking(bag: bagio.Bag, start_s: float = 0.0) -> PoseTracking:
    """The tool poses of ``controller/ee_pose`` and the reference of the (first) /cartesian_trajectory.

    ``start_s``: sim time the trajectory started (its header stamp when nonzero).
    """
    rows = bag.messages("/controller/ee_pose")
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in rows])  # sim time
    p = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for _, m in rows])
    R = np.array([ori.matrix_from_quaternion([m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                                              m.pose.orientation.w]) for _, m in rows])
    msg = bag.messages("/cartesian_trajectory")[0][1]
    t0 = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec or start_s
    t_ref = np.array([t0 + pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec for pt in msg.points])
    p_ref = np.array([[pt.transforms[0].translation.x, pt.transforms[0].translation.y,
                       pt.transforms[0].translation.z] for pt in msg.points])
    R_ref = np.array([ori.matrix_from_quaternion([pt.transforms[0].rotation.x, pt.transforms[0].rotation.y,
                                                  pt.transforms[0].rotation.z, pt.transforms[0].rotation.w])
                      for pt in msg.points])
    return PoseTracking(t, p, R, t_ref, p_ref, R_ref)


def _yaw(R: FloatArray) -> FloatArray:
    return np.unwrap(np.array([math.atan2(r[1, 0], r[0, 0]) for r in R]))


def plot_pose_tracking(bag_dir: str | Path, out_png: str | Path, via_times: tuple[float, ...] = ()) -> Path:
    """Write the PNG (x, y, z [m] and yaw [rad] against time, reference dashed); returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with bagio.open_bag(bag_dir) as bag:
        tr = pose_tracking(bag)
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), sharex=True)
    for k, name in enumerate("xyz"):
        axes[k].plot(tr.t, tr.p[:, k], label="tool")
        axes[k].plot(tr.t_ref, tr.p_ref[:, k], "--", label="reference")
        axes[k].set_ylabel(f"{name} [m]")
    axes[3].plot(tr.t, _yaw(tr.R), label="tool")
    axes[3].plot(tr.t_ref, _yaw(tr.R_ref), "--", label="reference")
    axes[3].set_ylabel("yaw [rad]")
    axes[3].set_xlabel("t [s]")
    for ax in axes:
        for tv in via_times:
            ax.axvline(tv, color="grey", linewidth=0.5)
        ax.grid(True, linewidth=0.3)
    axes[0].legend(loc="best")
    fig.suptitle("tool pose against its SE(3) reference")
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
