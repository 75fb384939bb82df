"""``rc2 bench NAME``: benchmarks that print ratios measured side by side in one run."""

from __future__ import annotations

import importlib
import sys

BENCHES: dict[str, tuple[str, str]] = {
    "sim": ("rc2_sim.bench", "pybullet steps/s without ROS vs the sim node in lockstep with an echo controller"),
    "lockstep": ("rc2_bringup.bench_lockstep", "JointState ping-pong bound vs lockstep sim+controller rate"),
    "control": ("rc2_control.bench", "per-step compute time of every control law vs Pinocchio RNEA"),
    "collision": ("rc2_control.bench_collision", "collision detection delay, isolation, identification, cost"),
}


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        sys.stdout.write("usage: rc2 bench NAME [ARGS...]\n\nbenchmarks:\n")
        for name, (_m, text) in BENCHES.items():
            sys.stdout.write(f"  {name:10s} {text}\n")
        return 0 if argv else 2
    if argv[0] not in BENCHES:
        sys.stderr.write(f"rc2 bench: unknown benchmark '{argv[0]}' (one of {', '.join(BENCHES)})\n")
        return 2
    module = importlib.import_module(BENCHES[argv[0]][0])
    return int(module.main(argv[1:]) or 0)
