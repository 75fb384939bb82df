"""``rc2 bench control``: per-step compute time of every control law next to Pinocchio's RNEA.

For each robot (default planar_2r and the 7-DOF iiwa7) every registered torque law is stepped on
random states along a reference, and its median time per step is printed next to the time of one
``pinocchio.rnea`` call (raw binding) and of ``RobotModel.inverse_dynamics`` (our wrapper) measured
in the same run; the ratio law / RNEA says how many inverse-dynamics evaluations a law costs.
The last line is JSON: ``{"robot": {"rnea_us": ..., "laws": {"pd": {"us": ..., "ratio": ...}}}}``.

References:
    002 section 13.2.2 (real-time computation with Newton-Euler); the course's control laws, 002 eqs. (75)-(124).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.model import RobotModel

DEFAULT_ROBOTS = ("planar_2r", "iiwa7")


def _median_time_us(fn: Callable[[int], object], steps: int, repeats: int) -> float:
    """Median over ``repeats`` runs of the mean time per call of ``fn(k)`` for k in range(steps) [us]."""
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            fn(k)
        runs.append((time.perf_counter() - t0) / steps * 1e6)
    return float(np.median(runs))


def bench_robot(robot: str, steps: int = 500, repeats: int = 5, seed: int = 0) -> dict[str, object]:
    """Time every law on one robot. Returns {"n": dof, "rnea_us", "wrapper_id_us", "laws": {name: {us, ratio}}}."""
    model = RobotModel.from_robot(robot)
    n = model.nv
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1.0, 1.0, (steps, n))
    QD = rng.uniform(-1.0, 1.0, (steps, n))
    QDD = rng.uniform(-1.0, 1.0, (steps, n))
    pmodel = pin.buildModelFromUrdf(str(model.urdf_path))
    pdata = pmodel.createData()
    if pmodel.nq != n:
        raise ValueError(f"{robot}: raw RNEA timing needs nq == nv (continuous joints present)")
    rnea_us = _median_time_us(lambda k: pin.rnea(pmodel, pdata, Q[k], QD[k], QDD[k]), steps, repeats)
    wrapper_us = _median_time_us(lambda k: model.inverse_dynamics(Q[k], QD[k], QDD[k]), steps, repeats)
    x0 = model.fk(np.zeros(n))[:3, 3]
    laws: dict[str, dict[str, float]] = {}
    for name in sorted(LAWS):
        cls = LAWS[name]
        if cls.command_mode != "torque":
            continue
        law = make_law(name, model)
        ref = Reference(n)
        ref.x = x0.copy()

        def one(k: int, law=law, ref=ref) -> object:  # type: ignore[no-untyped-def]
            ref.q[:] = Q[k - 1] if k else Q[0]
            ref.qd[:] = QD[k - 1] if k else QD[0]
            ref.qdd[:] = QDD[k]
            return law.step(k * 1e-3, Q[k], QD[k], ref)

        us = _median_time_us(one, steps, repeats)
        laws[name] = {"us": round(us, 2), "ratio": round(us / rnea_us, 1)}
    return {"n": n, "rnea_us": round(rnea_us, 2), "wrapper_id_us": round(wrapper_us, 2), "laws": laws}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench control", description=__doc__.split("\n")[0] if __doc__ else "")
    ap.add_argument("--robots", nargs="+", default=list(DEFAULT_ROBOTS), help="robots of config/robots")
    ap.add_argument("--steps", type=int, default=500, help="law steps per timing run")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs (the median is reported)")
    args = ap.parse_args(argv)
    results: dict[str, object] = {}
    for robot in args.robots:
        res = bench_robot(robot, args.steps, args.repeats)
        results[robot] = res
        sys.stdout.write(f"\n{robot} ({res['n']} DOF): pinocchio.rnea {res['rnea_us']} us, "
                         f"RobotModel.inverse_dynamics {res['wrapper_id_us']} us\n")
        sys.stdout.write(f"  {'law':26s} {'us/step':>9s} {'x RNEA':>8s}\n")
        laws = res["laws"]
        assert isinstance(laws, dict)
        for name, v in laws.items():
            sys.stdout.write(f"  {name:26s} {v['us']:9.1f} {v['ratio']:8.1f}\n")
    sys.stdout.write(json.dumps(results) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
