"""``rc2 bench qp``: slack QP (quadprog / proxqp / osqp) against SNS: task error, bound violation, time per solve.

The same random problems are given to every method: a planar_3r state (q, q̇) drawn near its joint
bounds, a desired task (end-effector x-z) acceleration, and the joint acceleration bounds of one
control step (:func:`rc2_control.qp_redundancy.joint_acceleration_bounds`: position range, velocity
and acceleration bounds). Measured side by side in one run:

- SNS at acceleration level (:func:`rc2_control.redundancy.sns_acceleration`, 002 §2.6.1): the task
  direction is kept and its size scaled;
- the slack QP of 002 eqs. (26)-(27) (:func:`rc2_control.qp_redundancy.qp_acceleration`) through
  ``qpsolvers`` with each installed solver: the least-squares task error.

For each: task error ‖J q̈ − (r̈ − J̇ q̇)‖ (mean, max), the share of problems solved exactly (error
< 1e-3), the largest violation of the joint bounds (on problems with a non-empty box, and on the
others), the median time per solve and solver failures; the QP solvers also against each other (max
difference of q̈ to quadprog's). Bounds that one step cannot satisfy (a joint too fast to stop) are
given to SNS as the nearest non-empty box.

References:
    002 §2.6.1 (SNS), §3.2 eqs. (26)-(27) (QP with slack variables).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
import numpy.typing as npt

from rc2_control import qp_redundancy as qp
from rc2_control import redundancy as rd
from rc2_control.model import RobotModel

FloatArray = npt.NDArray[np.float64]
ROWS = [0, 2]  # task rows: world x, z (the course's planar x, y)
Q_LIM = 1.5  # joint range used here [rad] (the URDF's ±2π would never bind)
V_MAX = 2.0  # [rad/s]
A_MAX = 20.0  # [rad/s^2]
EXACT = 1e-3  # task error below this counts as "task executed exactly" [m/s^2] (the QP's damping μ = 1e-3
# leaves ~1e-5 m/s^2 on a feasible task)


def problems(count: int, seed: int) -> list[tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]]:
    model = RobotModel.from_robot("planar_3r")
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-Q_LIM, Q_LIM, 3)
        qd = rng.uniform(-V_MAX, V_MAX, 3)
        J = model.jacobian(q)[:3][ROWS]
        jdqd = model.jacobian_dot_qd(q, qd)[:3][ROWS]
        xdd = rng.normal(scale=8.0, size=2)
        out.append((J, xdd, jdqd, q, qd))
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="rc2 bench qp", description=__doc__.splitlines()[0].split(": ", 1)[1])
    parser.add_argument("--problems", type=int, default=2000, help="number of random problems (default 2000)")
    parser.add_argument("--dt", type=float, default=0.02, help="control step of the bounds [s] (default 0.02)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")  # qpsolvers' sparse-conversion notes for OSQP, once per call
    probs = problems(args.problems, args.seed)
    bounds = [qp.joint_acceleration_bounds(q, qd, [-Q_LIM] * 3, [Q_LIM] * 3, V_MAX, A_MAX, args.dt)
              for _, _, _, q, qd in probs]
    methods = ["sns", *[s for s in qp.SOLVERS if s in __import__("qpsolvers").available_solvers]]
    results: dict[str, dict[str, FloatArray]] = {}
    for name in methods:
        err, viol, dur = np.zeros(len(probs)), np.zeros(len(probs)), np.zeros(len(probs))
        qdd_all = np.zeros((len(probs), 3))
        failed = 0
        for i, ((J, xdd, jdqd, _, _), (lo, hi)) in enumerate(zip(probs, bounds)):
            t0 = time.perf_counter()
            if name == "sns":
                lo_s, hi_s = np.minimum(lo, hi), np.maximum(lo, hi)
                x = rd.sns_acceleration(J, xdd, jdqd, lo_s, hi_s).command
            else:
                try:
                    x = qp.qp_acceleration(J, xdd, jdqd, lo, hi, A_MAX, solver=name).qdd
                except qp.QPError:
                    failed += 1
                    x = np.zeros(3)
            dur[i] = time.perf_counter() - t0
            err[i] = np.linalg.norm(J @ x - (xdd - jdqd))
            viol[i] = max(0.0, float(np.max(lo - x)), float(np.max(x - hi)))
            qdd_all[i] = x
        results[name] = {"err": err, "viol": viol, "dur": dur, "qdd": qdd_all, "failed": np.array([failed])}
    empty_mask = np.array([bool(np.any(lo > hi)) for lo, hi in bounds])
    empty = int(empty_mask.sum())
    print(f"{len(probs)} problems on planar_3r (dt = {args.dt} s, |q| <= {Q_LIM} rad, |qd| <= {V_MAX} rad/s, "
          f"|qdd| <= {A_MAX} rad/s^2); {empty} with an empty box (a joint cannot stop in one step)")
    print(f"{'method':10s} {'mean err':>10s} {'max err':>10s} {'exact %':>8s} {'viol box':>10s} {'viol empty':>10s} "
          f"{'median us':>10s} {'vs sns':>7s} {'dq vs quadprog':>15s} {'failed':>7s}")
    t_sns = float(np.median(results["sns"]["dur"]))
    ref = results.get("quadprog")
    for name, r in results.items():
        t_med = float(np.median(r["dur"]))
        dq = "" if ref is None or name == "sns" else f"{np.abs(r['qdd'] - ref['qdd']).max():.1e}"
        viol_box, viol_empty = r["viol"][~empty_mask].max(), r["viol"][empty_mask].max(initial=0.0)
        print(f"{name:10s} {r['err'].mean():10.3g} {r['err'].max():10.3g} {100 * np.mean(r['err'] < EXACT):8.1f} "
              f"{viol_box:10.3g} {viol_empty:10.3g} {1e6 * t_med:10.1f} {t_med / t_sns:7.2f} {dq:>15s} "
              f"{int(r['failed'][0]):7d}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
