"""``rc2 bench topp``: time-optimal path timing, rc2's own against toppra (minimum time, runtime, worst torque excess).

Two problems, each solved by ``rc2_planning.topp.time_optimal`` and by ``toppra`` (if installed) on
the same path, grid size and limits:

- ``pendulum``: the swing-up of the pendulum from 0 to pi along the straight joint path under its
  200 N m limit (exact minimum time 0.936288 s: bang-bang in torque, closed form by quadrature);
- ``iiwa7``: a natural cubic spline through four joint configurations of the 7-DOF arm under the
  LBR iiwa 7 R800 data-sheet torque limits (176, 176, 110, 110, 110, 40, 40) N m.

For each solver the benchmark prints the minimum time, the runtime (median of ``--repeats``), and the
worst torque-limit use ``max |tau_i(t)| / tau_max_i`` over ``--dense`` evenly spaced instants of the
timed motion (the torque is the model's inverse dynamics of the output q, qd, qdd, so it also sees
what happens between grid points), then ratios ours / toppra. toppra runs twice: with its defaults
(collocation, spline through the timed grid) and with its interpolation scheme and constant-
acceleration output (the same output form as ours). The last line is JSON.

References:
    002 eq. (31), §21.0.4; Pham & Pham, IEEE T-RO 2018 (TOPP-RA, the method of ``toppra``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from rc2_control.model import RobotModel
from rc2_planning.topp import JointPath, LinePath, SplinePath, time_optimal

#: LBR iiwa 7 R800 maximum joint torques [N m] (KUKA data sheet).
IIWA7_TORQUE = (176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0)
IIWA7_WAYPOINTS = (
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (0.8, 0.6, -0.5, -1.2, 0.4, 0.9, -0.6),
    (-0.4, 1.0, 0.6, -0.6, -0.8, -0.5, 1.0),
    (0.5, 0.3, 0.2, -1.5, 0.9, 1.1, 0.3),
)


def pendulum_exact_time(inertia: float = 40.0 / 3.0, mgl: float = 98.1, tau: float = 200.0, n: int = 200_000) -> float:
    """Minimum swing-up time 0 -> pi of I qdd + mgl sin q = u, |u| <= tau, rest to rest (bang-bang quadrature).

    Accelerating: qd^2 = (2/I)(tau q - mgl (1 - cos q)); braking: qd^2 = (2/I)(tau (pi - q) + mgl (1 + cos q));
    the switch is at q* = pi/2 + mgl / tau. T = int dq / qd, with q = a + (b - a) w^2 at each end to remove the
    1/sqrt singularity (midpoint rule).
    """
    qs = math.pi / 2.0 + mgl / tau
    w = (np.arange(n) + 0.5) / n
    q1 = qs * w**2
    t1 = float(np.sum(2.0 * qs * w / np.sqrt(2.0 / inertia * (tau * q1 - mgl * (1.0 - np.cos(q1)))))) / n
    q2 = math.pi - (math.pi - qs) * w**2
    t2 = float(np.sum(2.0 * (math.pi - qs) * w
                      / np.sqrt(2.0 / inertia * (tau * (math.pi - q2) + mgl * (1.0 + np.cos(q2)))))) / n
    return t1 + t2


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    runs, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - t0)
    return float(np.median(runs)), out


def worst_torque_ratio(model: RobotModel, traj: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
                       duration: float, limit: np.ndarray, dense: int) -> float:
    """max over ``dense`` instants in [0, duration] and joints of |tau_i| / tau_max_i (inverse dynamics)."""
    t = np.linspace(0.0, duration, dense)
    q, qd, qdd = traj(t)
    worst = 0.0
    for j in range(t.size):
        tau = model.inverse_dynamics(q[j], qd[j], qdd[j])
        worst = max(worst, float(np.max(np.abs(tau) / limit)))
    return worst


def _toppra_solve(model: RobotModel, path: JointPath, limit: np.ndarray, intervals: int,
                  scheme: str) -> tuple[float, Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    import toppra as ta  # test extra only
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    class _Path(ta.interpolator.AbstractGeometricPath):  # type: ignore[misc]
        def __call__(self, s: Any, order: int = 0) -> np.ndarray:
            arr = np.atleast_1d(np.asarray(s, dtype=float))
            out = path.evaluate(arr)[order]
            return out if np.ndim(s) else out[0]

        @property
        def dof(self) -> int:
            return path.n

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([path.s_start, path.s_end])

    zero = np.zeros(path.n)

    def inv_dyn(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return model.inverse_dynamics(q, qd, qdd)

    interp = scheme == "interpolation"
    cons = constraint.JointTorqueConstraint(
        inv_dyn, np.column_stack([-limit, limit]), zero,
        discretization_scheme=(constraint.DiscretizationType.Interpolation if interp
                               else constraint.DiscretizationType.Collocation))
    grid = np.linspace(path.s_start, path.s_end, intervals + 1)
    inst = algo.TOPPRA([cons], _Path(), gridpoints=grid,
                       parametrizer="ParametrizeConstAccel" if interp else "ParametrizeSpline")
    traj = inst.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise RuntimeError("toppra found no parameterization")
    duration = float(traj.path_interval[1])

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tt = np.clip(t, 0.0, duration)
        return np.atleast_2d(traj(tt)), np.atleast_2d(traj(tt, 1)), np.atleast_2d(traj(tt, 2))

    return duration, evaluate


def problems() -> dict[str, tuple[RobotModel, JointPath, np.ndarray]]:
    """The benchmark problems: name -> (model, path, torque limit)."""
    pend = RobotModel.from_robot("pendulum")
    iiwa = RobotModel.from_robot("iiwa7")
    return {
        "pendulum": (pend, LinePath([0.0], [math.pi]), np.asarray(pend.effort_limit, dtype=float)),
        "iiwa7": (iiwa, SplinePath(np.array(IIWA7_WAYPOINTS)), np.array(IIWA7_TORQUE)),
    }


def run(names: list[str], intervals: int, repeats: int, dense: int) -> dict[str, Any]:
    """Solve each problem with each solver; returns the measured figures."""
    try:
        import toppra  # noqa: F401

        have_toppra = True
    except ImportError:
        have_toppra = False
    out: dict[str, Any] = {}
    for name, (model, path, limit) in problems().items():
        if name not in names:
            continue
        res: dict[str, Any] = {"intervals": intervals}
        if name == "pendulum":
            res["exact_s"] = pendulum_exact_time()
        def ours_solve(m: RobotModel = model, p: JointPath = path, lim: np.ndarray = limit) -> Any:
            return time_optimal(m, p, lim, intervals=intervals)

        rt, law = _median_time(ours_solve, repeats)
        ours = {"time_s": law.duration, "runtime_s": rt,
                "worst_ratio": worst_torque_ratio(model, law.evaluate, law.duration, limit, dense)}
        res["rc2"] = ours
        if have_toppra:
            for label, scheme in (("toppra", "collocation"), ("toppra_interp", "interpolation")):
                def theirs_solve(m: RobotModel = model, p: JointPath = path, lim: np.ndarray = limit,
                                 sc: str = scheme) -> Any:
                    return _toppra_solve(m, p, lim, intervals, sc)

                rt2, (dur, ev) = _median_time(theirs_solve, repeats)
                res[label] = {"time_s": dur, "runtime_s": rt2,
                              "worst_ratio": worst_torque_ratio(model, ev, dur, limit, dense)}
        out[name] = res
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench topp", description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--problems", nargs="+", default=["pendulum", "iiwa7"], choices=["pendulum", "iiwa7"])
    ap.add_argument("--intervals", type=int, default=1000, help="grid intervals of both solvers (default 1000)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per solver, median runtime (default 3)")
    ap.add_argument("--dense", type=int, default=20001, help="instants of the dense torque check (default 20001)")
    args = ap.parse_args(argv)
    res = run(args.problems, args.intervals, args.repeats, args.dense)
    for name, r in res.items():
        head = f"{name}: {r['intervals']} intervals"
        if "exact_s" in r:
            head += f", exact minimum time {r['exact_s']:.6f} s"
        print(head)
        print(f"  {'solver':14s} {'min time [s]':>13s} {'runtime [s]':>12s} {'worst |tau|/limit':>18s}")
        for label in ("rc2", "toppra", "toppra_interp"):
            if label in r:
                v = r[label]
                print(f"  {label:14s} {v['time_s']:13.6f} {v['runtime_s']:12.4f} {v['worst_ratio']:18.9f}")
        ours = r["rc2"]
        for label in ("toppra", "toppra_interp"):
            if label in r:
                v = r[label]
                ex_ours, ex_theirs = (max(w - 1.0, 0.0) * 100 for w in (ours["worst_ratio"], v["worst_ratio"]))
                print(f"  rc2 / {label}: time {ours['time_s'] / v['time_s']:.6f}, runtime "
                      f"{ours['runtime_s'] / v['runtime_s']:.3f}, worst excess over the limit "
                      f"{ex_ours:.3g} % vs {ex_theirs:.3g} %")
        if "toppra" not in r:
            print("  toppra is not installed: rc2 only")
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
