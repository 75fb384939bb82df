"""``rc2 bag record | info | plot | reindex``: rosbag2 tools that behave like ``ros2 bag``.

    rc2 bag record [-o DIR] [-s mcap|sqlite3] [-a | TOPIC ...]
    rc2 bag info DIR
    rc2 bag play DIR [-r RATE] [-l] [--topics T ...] [--clock [HZ]]
    rc2 bag plot DIR TOPIC FIELD [FIELD ...] -o out.png [--x header|receive|auto]
    rc2 bag reindex DIR
    rc2 bag add-tf DIR --robot NAME
    rc2 bag video DIR [--topic /camera/image_raw] -o out.mp4 [--fps F]

References: issue 3 (recorder and bag tools); ``ros2 bag`` command line of ROS 2 Jazzy.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path
from typing import Any

from rc2_bringup.bagio import Bag, BagError, open_bag, reindex
from rc2_bringup.topic_cli import ToolError

PROG = "rc2 bag"


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GiB"


def _when(ns: int) -> str:
    sec, nsec = divmod(ns, 1_000_000_000)
    dt = datetime.datetime.fromtimestamp(sec)
    return f"{dt.strftime('%b %e %Y %H:%M:%S')}.{nsec:09d} ({sec}.{nsec:09d})"


def ros_distro(bag: Bag) -> str:
    """``ros_distro`` of the bag's metadata.yaml ("unknown" when absent, as ros2 bag info says)."""
    meta = Path(bag.path) / "metadata.yaml"
    try:
        import yaml

        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return str(info.get("ros_distro") or "unknown")
    except (OSError, KeyError, TypeError, ValueError):
        return "unknown"


def info_text(bag: Bag, only_topics: bool = False) -> str:
    """The ``ros2 bag info`` (Jazzy) report of an open bag: the same fields in the same layout."""
    files = bag.files
    size = sum(f.stat().st_size for f in files)
    pad = " " * 19
    names = [f.name for f in files] or [""]
    lines = [
        "",
        f"Files:             {names[0]}",
        *[pad + n for n in names[1:]],
        f"Bag size:          {_size(size)}",
        f"Storage id:        {bag.storage_id}",
        f"ROS Distro:        {ros_distro(bag)}",
        f"Duration:          {bag.duration_s:.9f}s",
        f"Start:             {_when(bag.start_ns)}",
        f"End:               {_when(bag.end_ns)}",
        f"Messages:          {bag.message_count}",
    ]
    topics = bag.topics
    for i, (name, (msgtype, count)) in enumerate(topics.items()):
        head = "Topic information: " if i == 0 else pad
        lines.append(f"{head}Topic: {name} | Type: {msgtype} | Count: {count} | Serialization Format: cdr")
    if not topics:
        lines.append("Topic information: ")
    if not only_topics:
        lines += ["Service:           0", "Service information: "]
    lines.append("")
    return "\n".join(lines)


def make_figure(bag: Bag, topic: str, fields: list[str], x: str = "auto") -> Any:
    """One subplot per field, one line per column of the field, against time (matplotlib Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(fields), 1, sharex=True, squeeze=False, figsize=(9, 2.6 * len(fields) + 0.8))
    xlabel = "time [s]"
    for ax, field in zip(axes[:, 0], fields):
        series = bag.series(topic, field, x=x)
        for j, label in enumerate(series.labels):
            ax.plot(series.t, series.values[:, j], label=label, linewidth=1.0)
        ax.set_ylabel(field)
        ax.grid(True, alpha=0.3)
        if 0 < len(series.labels) <= 12:
            ax.legend(loc="best", fontsize="small")
        xlabel = "header stamp [s]" if series.axis == "header" else "receive time since the bag's start [s]"
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(f"{topic} ({bag.path.name})")
    fig.tight_layout()
    return fig


def _cmd_record(args: argparse.Namespace) -> int:
    if not args.all and not args.topics:
        sys.stderr.write(f"{PROG} record: give topics to record or -a/--all\n")
        return 2
    if args.all and args.topics:
        sys.stderr.write(f"{PROG} record: give either -a/--all or topics, not both\n")
        return 2
    from rc2_bringup import recorder

    ros_args = ["--ros-args", "-r", f"__node:={args.node_name}", "-p", f"storage:={args.storage}"]
    if args.output:
        ros_args += ["-p", f"output:={args.output}"]
    if args.topics:
        ros_args += ["-p", f"topics:={json.dumps(args.topics)}"]
    if args.include_hidden_topics:
        ros_args += ["-p", "include_hidden:=true"]
    return recorder.main([PROG, *ros_args])


def _cmd_info(args: argparse.Namespace) -> int:
    with open_bag(args.bag) as bag:
        sys.stdout.write(info_text(bag, only_topics=args.topic_name) + "\n")
        from rc2_bringup.bagcheck import check_expected

        counts = check_expected(bag, args.bag)
        if counts:  # a bag of `rc2 launch`: its steps against what the run had to record
            sys.stdout.write("Lockstep steps:    " + "\n                   ".join(c.line() for c in counts) + "\n")
            for c in counts:
                if not c.complete:
                    sys.stderr.write(f"warning: {c.topic} holds {c.got} of the {c.expected} steps it should "
                                     f"(first missing at t = {c.first_missing_s:.6f} s)\n")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    with open_bag(args.bag) as bag:
        fig = make_figure(bag, args.topic, args.fields, x=args.x)
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=args.dpi)
    sys.stdout.write(f"wrote {out}\n")
    return 0


def _cmd_reindex(args: argparse.Namespace) -> int:
    report = reindex(args.bag)
    for name in report.files:
        note = " (rewritten from its complete records)" if name in report.repaired else ""
        sys.stdout.write(f"{name}{note}\n")
    for topic, (msgtype, count) in report.topics.items():
        sys.stdout.write(f"  {topic} | {msgtype} | {count}\n")
    sys.stdout.write(f"wrote {Path(args.bag) / 'metadata.yaml'}: {report.message_count} messages\n")
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="rosbag2 tools (MCAP or sqlite3 bags)")
    sub = p.add_subparsers(dest="command", metavar="{record,info,play,plot,path,reindex,add-tf,video}")
    sub.required = True

    r = sub.add_parser("record", help="record topics into a new bag (Ctrl-C to stop)",
                       description="Record topics into a new bag; SIGINT/SIGTERM close it cleanly.")
    r.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    r.add_argument("-a", "--all", action="store_true", help="record every topic, discovering new ones")
    r.add_argument("-o", "--output", default="", help="bag directory to create (default rosbag2_<date>)")
    r.add_argument("-s", "--storage", default="mcap", choices=("mcap", "sqlite3"), help="storage plugin")
    r.add_argument("--include-hidden-topics", action="store_true", help="with -a: also hidden topics")
    r.add_argument("--node-name", default="rosbag2_recorder", help="name of the recorder node")
    r.set_defaults(func=_cmd_record)

    i = sub.add_parser("info", help="print a bag's topics, types, counts and duration",
                       description="Print a bag's files, size, storage, duration, topics and counts.")
    i.add_argument("bag", metavar="DIR", help="bag directory (or one .mcap/.db3 file)")
    i.add_argument("-t", "--topic-name", action="store_true", help="only display topic names, types and counts")
    i.set_defaults(func=_cmd_info)

    from rc2_bringup import bag_play

    y = sub.add_parser("play", help="replay a bag into the live graph (recorded QoS and timing)",
                       description=(bag_play.__doc__ or "").split("\n\n")[0])
    bag_play.add_arguments(y)
    y.set_defaults(func=bag_play.main_args)

    from rc2_bringup import bag_tf

    a = sub.add_parser("add-tf", help="add /tf, /tf_static and /robot_description (forward kinematics)",
                       description=(bag_tf.__doc__ or "").split("\n\n")[0])
    bag_tf.add_arguments(a)
    a.set_defaults(func=bag_tf.main_args)

    from rc2_bringup import bag_video

    v = sub.add_parser("video", help="encode a camera stream (sensor_msgs/Image) into an H.264 video",
                       description=(bag_video.__doc__ or "").split("\n\n")[0])
    bag_video.add_arguments(v)
    v.set_defaults(func=bag_video.main_args)

    pl = sub.add_parser("plot", help="plot message fields against time into a PNG",
                        description="Plot FIELDs of TOPIC against time, one subplot per field, e.g. "
                                    "'rc2 bag plot out/run /joint_states position velocity -o q.png' or "
                                    "'... controller/ee_pose pose.position.x -o x.png'.")
    pl.add_argument("bag", metavar="DIR", help="bag directory")
    pl.add_argument("topic", metavar="TOPIC", help="topic to plot")
    pl.add_argument("fields", nargs="+", metavar="FIELD", help="field path(s): position, pose.position.x, ...")
    pl.add_argument("-o", "--output", required=True, help="PNG file to write")
    pl.add_argument("--x", default="auto", choices=("auto", "header", "receive"),
                    help="time axis: header stamps, receive time (from the bag's start), or auto "
                         "(header when the message has one)")
    pl.add_argument("--dpi", type=int, default=110, help="resolution of the PNG")
    pl.set_defaults(func=_cmd_plot)

    from rc2_bringup import mobile_plot  # the x-y path of a mobile robot (docs/mobile.md)

    mobile_plot.add_parser(sub)

    x = sub.add_parser("reindex", help="rebuild metadata.yaml of a bag whose recorder was killed (not a live bag)",
                       description="Rebuild metadata.yaml from the storage files; a truncated MCAP is "
                                   "rewritten from its complete records, an sqlite3 database rolled back "
                                   "to its last commit.")
    x.add_argument("bag", metavar="DIR", help="bag directory")
    x.set_defaults(func=_cmd_reindex)
    return p


def main(argv: list[str] | None = None) -> int:
    """``rc2 bag ...``; returns the exit status (2 for usage errors, 1 for a bag error)."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        ns = parser().parse_args(args)
    except SystemExit as exc:  # argparse: --help -> 0, usage error -> 2
        return int(exc.code or 0)
    try:
        return int(ns.func(ns))
    except BagError as exc:
        sys.stderr.write(f"{PROG} {ns.command}: {exc}\n")
        return 1
    except ToolError as exc:
        sys.stderr.write(f"{PROG} {ns.command}: {exc}\n")
        return 1


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
