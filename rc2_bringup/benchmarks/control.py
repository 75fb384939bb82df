"""``rc2 bench control``: model wrapper vs raw Pinocchio per operation, and per-step time of every control law.

For each robot (default planar_2r and the 7-DOF iiwa7):

- every ``RobotModel`` operation (inertia, coriolis, gravity, nle, inverse/forward dynamics, regressor,
  momentum, fk, jacobian, jacobian_dot_qd) is timed as the raw Pinocchio calls it wraps, as the checked
  method and as ``RobotModel.unchecked`` (the control-loop fast path), interleaved in the same run; the
  table prints the ratios checked / raw and unchecked / raw (the goal of issue 11: unchecked <= 1.2).
  Each figure is the fastest of 8 x ``--repeats`` (>= 40) interleaved blocks of 200 calls on random
  states (robust against a loaded machine), less the cost of the same loop calling an empty function
  (loop, indexing and one Python call are common to all);
- every registered torque law is stepped on random states along a reference, and its median time per
  step is printed next to the time of one ``pinocchio.rnea`` call (raw binding), so the ratio law / RNEA
  says how many inverse-dynamics evaluations a law costs.

The last line is JSON: ``{"robot": {"rnea_us": ..., "operations": {...}, "laws": {"pd": {"us": ...}}}}``.

References:
    002 section 13.2.2 (real-time computation with Newton-Euler); the course's control laws, 002 eqs. (75)-(124).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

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


def _operations(model: RobotModel, pmodel: Any, pdata: Any) -> dict[str, tuple[Callable[..., object], ...]]:
    """Operation -> (raw Pinocchio, checked wrapper, unchecked wrapper), each called as f(q, qd, qdd)."""
    fast = model.unchecked
    fid = model.frame_id()
    lwa = pin.LOCAL_WORLD_ALIGNED
    zero = np.zeros(model.nv)

    def raw_fk(q: Any, v: Any, a: Any) -> object:
        pin.forwardKinematics(pmodel, pdata, q)
        return pin.updateFramePlacement(pmodel, pdata, fid).homogeneous

    def raw_jdot(q: Any, v: Any, a: Any) -> object:
        pin.forwardKinematics(pmodel, pdata, q, v, zero)
        return np.array(pin.getFrameClassicalAcceleration(pmodel, pdata, fid, lwa).vector)

    return {
        "inertia": (lambda q, v, a: pin.crba(pmodel, pdata, q), lambda q, v, a: model.inertia(q),
                    lambda q, v, a: fast.inertia(q)),
        "coriolis": (lambda q, v, a: pin.computeCoriolisMatrix(pmodel, pdata, q, v),
                     lambda q, v, a: model.coriolis(q, v), lambda q, v, a: fast.coriolis(q, v)),
        "gravity": (lambda q, v, a: pin.computeGeneralizedGravity(pmodel, pdata, q), lambda q, v, a: model.gravity(q),
                    lambda q, v, a: fast.gravity(q)),
        "nle": (lambda q, v, a: pin.nonLinearEffects(pmodel, pdata, q, v), lambda q, v, a: model.nle(q, v),
                lambda q, v, a: fast.nle(q, v)),
        "inverse_dynamics": (lambda q, v, a: pin.rnea(pmodel, pdata, q, v, a),
                             lambda q, v, a: model.inverse_dynamics(q, v, a),
                             lambda q, v, a: fast.inverse_dynamics(q, v, a)),
        "forward_dynamics": (lambda q, v, a: pin.aba(pmodel, pdata, q, v, a),
                             lambda q, v, a: model.forward_dynamics(q, v, a),
                             lambda q, v, a: fast.forward_dynamics(q, v, a)),
        "regressor": (lambda q, v, a: pin.computeJointTorqueRegressor(pmodel, pdata, q, v, a),
                      lambda q, v, a: model.regressor(q, v, a), lambda q, v, a: fast.regressor(q, v, a)),
        "momentum": (lambda q, v, a: pin.crba(pmodel, pdata, q) @ v, lambda q, v, a: model.momentum(q, v),
                     lambda q, v, a: fast.momentum(q, v)),
        "fk": (raw_fk, lambda q, v, a: model.fk(q), lambda q, v, a: fast.fk(q)),
        "jacobian": (lambda q, v, a: pin.computeFrameJacobian(pmodel, pdata, q, fid, lwa),
                     lambda q, v, a: model.jacobian(q), lambda q, v, a: fast.jacobian(q)),
        "jacobian_dot_qd": (raw_jdot, lambda q, v, a: model.jacobian_dot_qd(q, v),
                            lambda q, v, a: fast.jacobian_dot_qd(q, v)),
    }


def bench_operations(model: RobotModel, pmodel: Any, pdata: Any, Q: np.ndarray, QD: np.ndarray, QDD: np.ndarray,
                     repeats: int) -> dict[str, dict[str, float]]:
    """Per operation: raw / checked / unchecked time per call [us] and the two ratios to raw (see module doc)."""
    steps = Q.shape[0]
    rows = [(Q[k], QD[k], QDD[k]) for k in range(steps)]

    def block(fn: Callable[..., object]) -> float:
        t0 = time.perf_counter()
        for q, v, a in rows:
            fn(q, v, a)
        return float((time.perf_counter() - t0) / steps * 1e6)

    def empty(q: Any, v: Any, a: Any) -> None:
        return None

    out: dict[str, dict[str, float]] = {}
    for name, fns in _operations(model, pmodel, pdata).items():
        best = [float("inf")] * 4
        for _ in range(repeats):
            for i, fn in enumerate((empty, *fns)):
                best[i] = min(best[i], block(fn))
        base = best[0]
        raw, checked, fast = (max(b - base, 1e-3) for b in best[1:])
        out[name] = {"raw_us": round(raw, 3), "checked_us": round(checked, 3), "unchecked_us": round(fast, 3),
                     "checked_ratio": round(checked / raw, 3), "unchecked_ratio": round(fast / raw, 3)}
    return out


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
    # small blocks, many interleaved repeats, fastest kept: robust against a loaded machine's pauses
    operations = bench_operations(model, pmodel, pdata, Q[:200], QD[:200], QDD[:200], max(8 * repeats, 40))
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
    return {"n": n, "rnea_us": round(rnea_us, 2), "wrapper_id_us": round(wrapper_us, 2), "operations": operations,
            "laws": laws}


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
        sys.stdout.write(f"\n{robot} ({res['n']} DOF): RobotModel per call vs raw Pinocchio\n")
        sys.stdout.write(f"  {'operation':18s} {'raw us':>8s} {'checked':>8s} {'unchecked':>10s} "
                         f"{'checked/raw':>12s} {'unchecked/raw':>14s}\n")
        ops = res["operations"]
        assert isinstance(ops, dict)
        for name, o in ops.items():
            sys.stdout.write(f"  {name:18s} {o['raw_us']:8.2f} {o['checked_us']:8.2f} {o['unchecked_us']:10.2f} "
                             f"{o['checked_ratio']:12.2f} {o['unchecked_ratio']:14.2f}\n")
        worst = max(ops.values(), key=lambda o: o["unchecked_ratio"])
        sys.stdout.write(f"  worst unchecked/raw {worst['unchecked_ratio']:.2f} (goal <= 1.2)\n")
        sys.stdout.write(f"\n{robot}: pinocchio.rnea {res['rnea_us']} us, "
                         f"RobotModel.inverse_dynamics {res['wrapper_id_us']} us\n")
        sys.stdout.write(f"  {'law':26s} {'us/step':>9s} {'x RNEA':>8s}\n")
        laws = res["laws"]
        assert isinstance(laws, dict)
        for name, v in laws.items():
            sys.stdout.write(f"  {name:26s} {v['us']:9.1f} {v['ratio']:8.1f}\n")
    sys.stdout.write(json.dumps(results) + "\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
