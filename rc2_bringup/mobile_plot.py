"""Planar paths of a mobile robot from a bag: x-y plot of odometry, ground truth and the plan (matplotlib Agg).

``rc2 bag path DIR -o path.png`` (or ``python -m rc2_bringup.mobile_plot``) draws, with equal axes,
every nav_msgs/Odometry topic (``pose.pose.position``: ``ground_truth/odom`` continuous, ``odom``),
every nav_msgs/Path topic (its last message, e.g. ``plan``) and every geometry_msgs/PoseStamped topic
(``goal_pose``: markers) of the bag, or only ``--topics``; start and end of each Odometry path marked.
The layout of Figs. S11.3, S11.5, S11.6 of 003 (Cartesian motion of the unicycle).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from rc2_bringup.bagio import Bag, BagError, normalize_topic, open_bag

FloatArray = npt.NDArray[np.float64]
ODOMETRY = "nav_msgs/msg/Odometry"
PATH = "nav_msgs/msg/Path"
POSE = "geometry_msgs/msg/PoseStamped"
PLANAR_TYPES = (ODOMETRY, PATH, POSE)


def planar_paths(bag: Bag, topics: list[str] | None = None) -> dict[str, tuple[str, FloatArray]]:
    """Topic -> (message type, x-y points shape (N, 2)) of the planar topics of a bag.

    Raises:
        BagError: a named topic is missing or not of a planar type.
    """
    names = [normalize_topic(t) for t in topics] if topics else [
        t for t, (ty, _n) in bag.topics.items() if ty in PLANAR_TYPES]
    out: dict[str, tuple[str, FloatArray]] = {}
    for name in names:
        ty = bag.msgtype(name)
        msgs = [m for _, m in bag.messages(name)]
        if ty == ODOMETRY:
            pts = [(m.pose.pose.position.x, m.pose.pose.position.y) for m in msgs]
        elif ty == PATH:
            pts = [(p.pose.position.x, p.pose.position.y) for p in msgs[-1].poses] if msgs else []
        elif ty == POSE:
            pts = [(m.pose.position.x, m.pose.position.y) for m in msgs]
        else:
            raise BagError(f"'{name}' is {ty}, not one of {', '.join(PLANAR_TYPES)}")
        out[name] = (ty, np.asarray(pts, dtype=np.float64).reshape(-1, 2))
    return out


def path_figure(bag: Bag, topics: list[str] | None = None) -> Any:
    """x-y figure of :func:`planar_paths`, equal axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    for name, (ty, xy) in planar_paths(bag, topics).items():
        if not xy.size:
            continue
        if ty == POSE:
            ax.plot(xy[:, 0], xy[:, 1], "x", markersize=9, label=name)
        elif ty == PATH:
            ax.plot(xy[:, 0], xy[:, 1], "--", linewidth=1.0, label=name)
        else:
            line = ax.plot(xy[:, 0], xy[:, 1], linewidth=1.2, label=name)[0]
            ax.plot(xy[0, 0], xy[0, 1], "o", color=line.get_color())
            ax.plot(xy[-1, 0], xy[-1, 1], "s", color=line.get_color())
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(f"path ({bag.path.name}); o start, s end")
    fig.tight_layout()
    return fig


def add_parser(sub: Any) -> None:
    """The ``path`` subcommand of ``rc2 bag``."""
    pa = sub.add_parser("path", help="x-y plot of odometry, ground truth and plan topics into a PNG",
                        description="Plot the planar path of every Odometry, Path and PoseStamped topic "
                                    "(or only --topics) with equal axes, e.g. 'rc2 bag path out/p -o path.png'.")
    pa.add_argument("bag", metavar="DIR", help="bag directory")
    pa.add_argument("-o", "--output", required=True, help="PNG file to write")
    pa.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="topics to draw (default: all planar)")
    pa.add_argument("--dpi", type=int, default=110, help="resolution of the PNG")
    pa.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    with open_bag(args.bag) as bag:
        fig = path_figure(bag, args.topics)
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=args.dpi)
    sys.stdout.write(f"wrote {out}\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rc2_bringup.mobile_plot", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command")
    add_parser(sub)
    args = p.parse_args(["path", *(sys.argv[1:] if argv is None else argv)])
    try:
        return run(args)
    except BagError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 1


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
