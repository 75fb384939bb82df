"""``rc2 bench trajectories``: trajectory generation against Robotics Toolbox ``jtraj`` and SciPy ``CubicSpline``.

Generation = building the trajectory and evaluating position, velocity and acceleration at N times,
the way a planner uses it. Measured side by side in one run: batches of calls, the reference's and
rc2's interleaved, and the fastest batch of each (the one least disturbed by other load on the
machine) is its time:

- **quintic**: rest-to-rest quintic of 002 eq. (198) for n joints, ``rc2_planning.timing.Quintic(q0, q1,
  T).evaluate(t)`` against ``roboticstoolbox.jtraj(q0, q1, t)`` (same polynomial: the results are
  compared too). Skipped with a message when roboticstoolbox-python is not installed (it is an
  optional test extra).
- **cubic spline**: k waypoints, n joints, ``rc2_planning.multipoint.CubicSpline(times, points,
  boundary)`` + ``evaluate(t)`` against ``scipy.interpolate.CubicSpline(times, points, bc_type)`` and its
  values and first two derivatives, for the natural and the clamped (rest) boundary conditions (the
  same spline: compared too). The 003 Problem 4.4 "virtual" boundary (SciPy has no counterpart) is
  timed alone.

Ratio = rc2 time / reference time (<= 1.0: rc2 is no slower). The last line printed is JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from rc2_planning.multipoint import CubicSpline
from rc2_planning.timing import Quintic

AGREE_TOL = 1e-9  # the same polynomials in float64: agreement to rounding (relative to the motion's size)


def _time_pair(fa: Callable[[], Any], fb: Callable[[], Any], reps: int, batches: int = 7) -> tuple[float, float]:
    """Time per call [us] of ``fa`` and ``fb``: the fastest of ``batches`` interleaved batches of each."""
    ta: list[float] = []
    tb: list[float] = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(reps):
            fa()
        ta.append((time.perf_counter() - t0) / reps * 1e6)
        t0 = time.perf_counter()
        for _ in range(reps):
            fb()
        tb.append((time.perf_counter() - t0) / reps * 1e6)
    return min(ta), min(tb)


def _time_one(f: Callable[[], Any], reps: int, batches: int = 7) -> float:
    out = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(reps):
            f()
        out.append((time.perf_counter() - t0) / reps * 1e6)
    return min(out)


def bench_quintic(n: int, samples: int, reps: int) -> dict[str, Any] | None:
    try:
        from roboticstoolbox import jtraj
    except ImportError:
        print("quintic vs jtraj: skipped (roboticstoolbox-python is not installed; `pip install -e .[test]`)")
        return None
    rng = np.random.default_rng(0)
    q0, q1 = rng.uniform(-2.0, 2.0, n), rng.uniform(-2.0, 2.0, n)
    T = 2.0
    t = np.linspace(0.0, T, samples)

    def ours() -> Any:
        return Quintic(q0, q1, T).evaluate(t)

    def theirs() -> Any:
        tr = jtraj(q0, q1, t)
        return tr.q, tr.qd, tr.qdd

    a, b = ours(), theirs()
    err = max(float(np.max(np.abs(x - y))) for x, y in zip(a, b)) / max(1.0, float(np.max(np.abs(q1 - q0))))
    t_ours, t_ref = _time_pair(ours, theirs, reps)
    return {"n": n, "samples": samples, "rc2_us": round(t_ours, 1), "jtraj_us": round(t_ref, 1),
            "ratio": round(t_ours / t_ref, 3), "max_difference": err}


def bench_spline(n: int, k: int, samples: int, reps: int, boundary: str) -> dict[str, Any]:
    from scipy.interpolate import CubicSpline as SciPySpline

    rng = np.random.default_rng(1)
    times = np.cumsum(rng.uniform(0.5, 1.5, k)) - 0.5
    points = rng.uniform(-2.0, 2.0, (k, n))
    t = np.linspace(times[0], times[-1], samples)
    bc = "natural" if boundary == "natural" else ((1, np.zeros(n)), (1, np.zeros(n)))

    def ours() -> Any:
        return CubicSpline(times, points, boundary=boundary).evaluate(t)

    def theirs() -> Any:
        s = SciPySpline(times, points, bc_type=bc)
        return s(t), s(t, 1), s(t, 2)

    a, b = ours(), theirs()
    err = max(float(np.max(np.abs(x - y))) for x, y in zip(a, b)) / max(1.0, float(np.max(np.abs(points))))
    t_ours, t_ref = _time_pair(ours, theirs, reps)
    return {"boundary": boundary, "n": n, "waypoints": k, "samples": samples, "rc2_us": round(t_ours, 1),
            "scipy_us": round(t_ref, 1), "ratio": round(t_ours / t_ref, 3), "max_difference": err}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench trajectories", description=__doc__.split("\n\n")[0])
    ap.add_argument("--joints", type=int, default=7, help="joints n (default %(default)s)")
    ap.add_argument("--reps", type=int, default=200, help="calls per timing batch (default %(default)s)")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    n = args.joints
    results: dict[str, Any] = {"quintic": [], "spline": []}
    for samples in (100, 1000, 10000):
        r = bench_quintic(n, samples, max(10, args.reps * 100 // samples) if samples > 1000 else args.reps)
        if r is None:
            break
        results["quintic"].append(r)
        print(f"quintic, {n} joints, {samples:5d} samples: rc2 {r['rc2_us']:8.1f} us, jtraj {r['jtraj_us']:8.1f} us, "
              f"ratio {r['ratio']:.3f} (max difference {r['max_difference']:.1e})")
    for boundary in ("natural", "clamped"):
        for k, samples in ((5, 100), (10, 1000), (50, 1000), (200, 10000)):
            reps = max(10, args.reps * 100 // samples) if samples > 1000 or k > 50 else args.reps
            r = bench_spline(n, k, samples, reps, boundary)
            results["spline"].append(r)
            print(f"cubic spline ({boundary}), {n} joints, {k:3d} points, {samples:5d} samples: rc2 "
                  f"{r['rc2_us']:8.1f} us, SciPy {r['scipy_us']:8.1f} us, ratio {r['ratio']:.3f} "
                  f"(max difference {r['max_difference']:.1e})")
    rng = np.random.default_rng(2)
    times = np.cumsum(rng.uniform(0.5, 1.5, 10))
    points = rng.uniform(-2.0, 2.0, (10, n))
    t = np.linspace(times[0], times[-1], 1000)
    virt = _time_one(lambda: CubicSpline(times, points, boundary="virtual").evaluate(t), args.reps)
    results["virtual_spline_us"] = round(virt, 1)
    print(f"cubic spline (virtual, 003 Problem 4.4), {n} joints, 10 points, 1000 samples: rc2 {virt:.1f} us")
    ratios = [r["ratio"] for r in results["quintic"] + results["spline"]]
    worst = max(ratios) if ratios else float("nan")
    results["worst_ratio"] = worst
    bad = [r for r in results["quintic"] + results["spline"] if r["max_difference"] > AGREE_TOL]
    print(f"worst ratio {worst:.3f} ({'rc2 no slower' if worst <= 1.0 else 'rc2 slower somewhere'}); "
          f"{'all results agree' if not bad else f'{len(bad)} results differ by more than {AGREE_TOL:g}'}")
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
