"""PNG plots of a visual-servoing bag: feature paths in the image and the feature error norm.

``python -m rc2_bringup.vision_plots BAG_DIR OUT_DIR [--desired u1 v1 u2 v2 ...] [--size W H]``
writes ``feature_paths.png`` (each feature's path in pixel coordinates, u right, v down, start o,
end x, desired +) and ``feature_error.png`` (||s - s*|| in pixels against sim time, log scale) from
the bag's ``/vision/features`` (geometry_msgs/PolygonStamped).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rc2_bringup import bagio


def feature_paths(bag: Any, topic: str = "/vision/features") -> tuple[np.ndarray, np.ndarray]:
    """(t [s], uv (K, n, 2) [px]) of the complete feature sets of a bag (empty polygons left out)."""
    rows = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, [[p.x, p.y] for p in m.polygon.points])
            for _ns, m in bag.messages(topic)]
    n = max((len(uv) for _t, uv in rows), default=0)
    kept = [(t, uv) for t, uv in rows if len(uv) == n and n > 0]
    if not kept:
        return np.zeros(0), np.zeros((0, 0, 2))
    return np.array([t for t, _uv in kept]), np.array([uv for _t, uv in kept], dtype=float)


def plot_vision(bag_dir: str | Path, out_dir: str | Path, desired: np.ndarray | None = None,
                size: tuple[int, int] | None = None) -> tuple[list[Path], np.ndarray, np.ndarray]:
    """Write the two PNGs; returns (paths, t, uv) of what was plotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with bagio.open_bag(bag_dir) as bag:
        t, uv = feature_paths(bag)
    if uv.size == 0:
        raise ValueError(f"{bag_dir}: no complete feature sets on /vision/features")
    written = []
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    for i in range(uv.shape[1]):
        line = ax.plot(uv[:, i, 0], uv[:, i, 1], linewidth=1.2, label=f"feature {i}")[0]
        ax.plot(uv[0, i, 0], uv[0, i, 1], "o", color=line.get_color(), fillstyle="none")
        ax.plot(uv[-1, i, 0], uv[-1, i, 1], "x", color=line.get_color())
    if desired is not None:
        d = np.asarray(desired, dtype=float).reshape(-1, 2)
        ax.plot(d[:, 0], d[:, 1], "k+", markersize=12, label="desired")
    if size is not None:
        ax.set_xlim(-0.5, size[0] - 0.5)
        ax.set_ylim(size[1] - 0.5, -0.5)
    else:
        ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    ax.set_title("feature paths in the image")
    ax.legend(fontsize=8)
    path = out / "feature_paths.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    written.append(path)
    if desired is not None:
        err = np.linalg.norm((uv - np.asarray(desired, dtype=float).reshape(1, -1, 2)).reshape(len(t), -1), axis=1)
        fig, ax = plt.subplots(figsize=(6.4, 3.2))
        ax.semilogy(t, err, linewidth=1.2)
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel("||s - s*|| [px]")
        ax.set_title("feature error")
        ax.grid(True, which="both", alpha=0.3)
        path = out / "feature_error.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written, t, uv


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rc2_bringup.vision_plots", description=__doc__.splitlines()[0])
    ap.add_argument("bag", help="bag directory")
    ap.add_argument("out", help="output directory for the PNGs")
    ap.add_argument("--desired", type=float, nargs="*", default=None, help="desired features u1 v1 u2 v2 ... [px]")
    ap.add_argument("--size", type=int, nargs=2, default=None, metavar=("W", "H"), help="image size [px]")
    args = ap.parse_args(argv)
    try:
        paths, _t, _uv = plot_vision(args.bag, args.out, None if args.desired is None else np.array(args.desired),
                                     None if args.size is None else (args.size[0], args.size[1]))
    except (ValueError, OSError) as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    for p in paths:
        sys.stdout.write(f"{p}\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
