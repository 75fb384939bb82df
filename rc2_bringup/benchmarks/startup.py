"""``rc2 bench startup``: launch a scenario N times (K at once): hangs, failures, graph-ready times, lost data.

Each run is a real ``rc2 launch SCENARIO --duration D --record DIR`` (its own ROS domain, localhost
discovery, lockstep). A run *hangs* when it does not end by itself within its wall timeout (the
launcher then reports a wall or start-up timeout); it *fails* when it exits non-zero for any reason
(a bag missing steps included: the launcher checks every bag). The graph-ready time is the
launcher's own "graph ready after S s" line. Runs side by side load the machine as a test suite does.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

READY_RE = re.compile(r"^\[launch\] graph ready after ([0-9.]+) s", re.M)
HANG_RE = re.compile(r"wall timeout|start-up timeout", re.M)
MISSING_RE = re.compile(r"misses (\d+) steps of (\S+)", re.M)


@dataclass
class RunResult:
    index: int
    code: int
    wall_s: float
    ready_s: float | None
    hung: bool
    missing: list[str]
    tail: str


def launch_once(index: int, scenario: str, duration: float, out: Path, wall_timeout_s: float) -> RunResult:
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # each run takes a free domain of the launcher's pool
    t0 = time.monotonic()
    argv = [sys.executable, "-m", "rc2_bringup.cli", "launch", scenario, "--duration", repr(duration),
            "--record", str(out / f"run{index:04d}"), "--wall-timeout", repr(wall_timeout_s)]
    try:
        proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=wall_timeout_s + 60.0)
        code, text = proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as exc:
        partial = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        code, text = -1, f"{partial}\nthe launcher itself did not end within {wall_timeout_s + 60:g} s"
    m = READY_RE.search(text)
    return RunResult(index, code, time.monotonic() - t0, float(m.group(1)) if m else None,
                     hung=code == -1 or bool(HANG_RE.search(text)),
                     missing=[f"{t}: {n}" for n, t in MISSING_RE.findall(text)],
                     tail="\n".join(text.strip().splitlines()[-6:]))


def percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, max(0, round(q * (len(s) - 1))))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench startup", description=__doc__.splitlines()[0] if __doc__ else "")
    ap.add_argument("--runs", type=int, default=30, help="number of launches (default 30)")
    ap.add_argument("--parallel", type=int, default=3, help="launches at once (default 3)")
    ap.add_argument("--scenario", default="planar_2r_free_swing", help="scenario (default planar_2r_free_swing)")
    ap.add_argument("--duration", type=float, default=2.0, help="sim seconds per run (default 2)")
    ap.add_argument("--wall-timeout", type=float, default=120.0, help="wall s after which a run counts as hung")
    ap.add_argument("--keep", metavar="DIR", default=None, help="keep the bags in DIR (default: a temporary dir)")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.parallel < 1:
        ap.error("--runs and --parallel must be >= 1")
    out = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="rc2-bench-startup-"))
    out.mkdir(parents=True, exist_ok=True)
    results: list[RunResult] = []
    lock = threading.Lock()
    t0 = time.monotonic()

    def one(i: int) -> RunResult:
        r = launch_once(i, args.scenario, args.duration, out, args.wall_timeout)
        with lock:
            results.append(r)
            status = "HANG" if r.hung else ("ok" if r.code == 0 else f"FAIL {r.code}")
            ready = f"{r.ready_s:.2f} s" if r.ready_s is not None else "never"
            print(f"[{len(results)}/{args.runs}] run {i}: {status}, graph ready {ready}, {r.wall_s:.1f} s wall"
                  + (f", missing {r.missing}" if r.missing else ""), flush=True)
            if r.code != 0:
                print("    " + r.tail.replace("\n", "\n    "), flush=True)
        return r

    with ThreadPoolExecutor(max_workers=args.parallel) as pool:
        list(pool.map(one, range(args.runs)))
    wall = time.monotonic() - t0
    ready = [r.ready_s for r in results if r.ready_s is not None]
    hangs = sum(r.hung for r in results)
    failures = sum(r.code != 0 for r in results)
    lost = sum(bool(r.missing) for r in results)
    print()
    print(f"{args.runs} launches of {args.scenario} ({args.duration:g} s), {args.parallel} at once, {wall:.0f} s wall")
    if ready:
        print(f"graph ready [s]: median {statistics.median(ready):.2f}, p90 {percentile(ready, 0.9):.2f}, "
              f"max {max(ready):.2f}")
    print(f"hangs: {hangs}   failures: {failures}   runs with lost data: {lost}")
    print(json.dumps({"runs": args.runs, "parallel": args.parallel, "hangs": hangs, "failures": failures,
                      "lost_data": lost, "ready_median_s": statistics.median(ready) if ready else None,
                      "ready_max_s": max(ready) if ready else None}))
    if not args.keep:
        import shutil

        shutil.rmtree(out, ignore_errors=True)
    return 0 if hangs == 0 and failures == 0 else 1
