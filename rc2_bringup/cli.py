"""The ``rc2`` command: one entry point, subcommands dispatched lazily to their modules.

Each subcommand lives in the module that owns it and exposes ``main(argv: list[str]) -> int``;
importing is deferred so that ``rc2 --help`` stays fast and a broken optional module cannot take
the whole command down.
"""

from __future__ import annotations

import importlib
import sys

# name -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "sim": ("rc2_sim.nodes.sim_cli", "run the pybullet simulator node (rc2 sim --robot NAME)"),
    "launch": ("rc2_bringup.launch", "run a scenario: nodes as processes, lockstep, bag (rc2 launch FILE)"),
    "bag": ("rc2_bringup.bag_cli", "rosbag2 tools: record | info | plot | path | reindex"),
    "topic": ("rc2_bringup.topic_cli", "topic tools: list | info | echo | pub | hz"),
    "node": ("rc2_bringup.graph_cli", "node tools: list | info"),
    "param": ("rc2_bringup.param_cli", "parameter tools: list | get | dump"),
    "bench": ("rc2_bringup.bench", "benchmarks measured side by side in one run (rc2 bench --help lists them)"),
    "demo": ("rc2_bringup.demo", "run the main demo and leave a bag and PNG plots"),
    "scenarios": ("rc2_bringup.scenario", "list the scenarios in config/scenarios"),
    "course": ("rc2_bringup.course_cli", "the course atlas: items -> code, test, scenario (rc2 course QUERY)"),
    "identify": ("rc2_bringup.identify_cli", "identify the base dynamic parameters from a bag (002 §6)"),
    "view": ("rc2_bringup.view", "live view in the browser: robot, frames, camera, joint plots (Rerun)"),
    "sweep": ("rc2_bringup.sweep", "run a scenario over a parameter grid: one bag per run, metrics table + plot"),
}

USAGE = "usage: rc2 [-h] COMMAND [ARGS...]\n\nrc2: Robotics 2 as ROS 2 nodes.\n\ncommands:\n"


def _usage() -> str:
    width = max(len(k) for k in SUBCOMMANDS)
    lines = [f"  {name.ljust(width)}  {text}" for name, (_mod, text) in SUBCOMMANDS.items()]
    return USAGE + "\n".join(lines) + "\n\nRun 'rc2 COMMAND --help' for a command's options.\n"


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "help"):
        sys.stdout.write(_usage())
        return 0 if args else 2
    name, rest = args[0], args[1:]
    if name not in SUBCOMMANDS:
        sys.stderr.write(f"rc2: unknown command '{name}'\n\n{_usage()}")
        return 2
    from rc2_bringup.cliexit import NODE_COMMANDS, run_quietly

    def run() -> int:
        module = importlib.import_module(SUBCOMMANDS[name][0])
        return int(module.main(rest) or 0)

    return run_quietly(run, handle_signals=name not in NODE_COMMANDS)


def run() -> None:
    """The ``rc2`` program (console script): :func:`main`, then :func:`rc2_core.fastexit.exit_process`."""
    from rc2_core.fastexit import exit_process

    exit_process(main())


if __name__ == "__main__":
    run()
