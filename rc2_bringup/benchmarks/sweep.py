"""``rc2 bench sweep``: sweep throughput (runs per minute) against local workers, and Ray's overhead per run.

One scenario (default ``planar_2r_pid``, 0.3 sim s at 250 Hz) is swept over a kp grid of
``--runs`` values, once per worker count in ``--workers`` with the local process pool and once on
a local Ray instance (when ray is installed) with the largest worker count; each sweep writes to
its own temporary directory, so nothing is skipped. Printed: runs per minute for each executor,
the speed-up of K workers over one, and Ray's wall time per run minus the local pool's at the same
K (which includes starting the Ray instance, amortised over the runs).
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from pathlib import Path

from rc2_bringup import sweep


def _one(scenario: str, runs: int, workers: int, ray: str | None, duration: float, out: Path) -> tuple[float, int]:
    """(wall [s], runs ok); prints the reason of each failed run."""
    grid = {"controller.gains.kp": [[100.0 + 10.0 * i] * 2 for i in range(runs)]}
    t0 = time.monotonic()
    rows = sweep.sweep(scenario, grid, ["tracking_rms"], out, workers=workers, ray_address=ray, duration=duration,
                       # kd within the sampled stability bound at 250 Hz (the controller refuses others)
                       fixed={"sim.rate_hz": 250.0, "controller.gains.kd": [10.0, 10.0]}, log=lambda s: None)
    wall = time.monotonic() - t0
    for r in rows:
        if r["status"] != "ok":
            log = Path(out) / "runs" / r["run"] / "launch.log"
            last = log.read_text().strip().splitlines()[-1] if log.is_file() else ""
            print(f"  ({'ray' if ray else 'local'} x{workers}) {r['run']} failed: {r.get('error')}: {last}")
    return wall, sum(1 for r in rows if r["status"] == "ok")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench sweep", description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--scenario", default="planar_2r_pid")
    ap.add_argument("--runs", type=int, default=4, help="runs per sweep (default 4)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="local worker counts (default 1 2)")
    ap.add_argument("--duration", type=float, default=0.3, help="sim duration of each run [s]")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray measurement")
    args = ap.parse_args(argv)
    results: dict[str, tuple[float, int]] = {}
    with tempfile.TemporaryDirectory(prefix="rc2-bench-sweep-") as tmp:
        for k in args.workers:
            results[f"local x{k}"] = _one(args.scenario, args.runs, k, None, args.duration, Path(tmp) / f"l{k}")
        k_max = max(args.workers)
        if not args.no_ray and importlib.util.find_spec("ray") is not None:
            results[f"ray x{k_max}"] = _one(args.scenario, args.runs, k_max, "local", args.duration, Path(tmp) / "r")
    print(f"sweep of {args.runs} runs of {args.scenario} ({args.duration} sim s at 250 Hz):")
    base = results[f"local x{args.workers[0]}"][0]
    for name, (wall, ok) in results.items():
        print(f"  {name:10s} {wall:7.1f} s wall  {60.0 * args.runs / wall:6.1f} runs/min  "
              f"speed-up {base / wall:4.2f}  ({ok}/{args.runs} ok)")
    ray_key = f"ray x{max(args.workers)}"
    if ray_key in results:
        local = results[f"local x{max(args.workers)}"][0]
        print(f"  Ray overhead per run at {max(args.workers)} workers: "
              f"{(results[ray_key][0] - local) / args.runs:+.2f} s (Ray start-up amortised over {args.runs} runs)")
    else:
        print("  Ray: not installed (pip install ray) or --no-ray")
    return 0
