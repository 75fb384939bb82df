"""``rc2 bench ik``: rc2's joint-limited LM inverse kinematics vs Robotics Toolbox's ik_LM on iiwa7.

Both solvers get the same poses (forward kinematics of random configurations inside the joint
limits, so every pose is reachable) and the same robot (Robotics Toolbox loads rc2's own URDF; its
FK is checked against rc2's before timing). Each solution is judged by the same oracle, rc2's FK:
success = position error + orientation angle below ``--tol`` AND every joint inside the URDF limits.
Printed side by side: success rate, solutions within limits, median and mean time per solve, and
the time ratio rc2 / ik_LM (< 1: rc2 is faster). Robotics Toolbox (``roboticstoolbox-python``, test
extra) is optional: without it only rc2's figures are printed. The last line is JSON.

References:
    003 ch. 3 (inverse kinematics algorithms, damped least squares); rc2_control.ik.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import numpy as np

from rc2_control import orientation as ori
from rc2_control.ik import LevenbergMarquardtIK
from rc2_control.model import RobotModel


def _judge(model: RobotModel, q: np.ndarray, T_d: np.ndarray, tol: float) -> tuple[bool, bool]:
    """(pose reached within tol, inside the limits)."""
    inside = bool(np.all(q >= model.lower_limit) and np.all(q <= model.upper_limit))
    T = model.fk(q)
    err = float(np.linalg.norm(T[:3, 3] - T_d[:3, 3])) + ori.axis_angle(T_d[:3, :3] @ T[:3, :3].T)[1]
    return err < tol, inside


def _summary(times: list[float], ok: list[bool], inside: list[bool]) -> dict[str, float]:
    n = len(times)
    return {"success_rate": sum(o and i for o, i in zip(ok, inside, strict=True)) / n,
            "pose_reached": sum(ok) / n, "within_limits": sum(inside) / n,
            "median_ms": float(np.median(times)) * 1e3, "mean_ms": float(np.mean(times)) * 1e3}


def run(n_poses: int, seed: int, tol: float) -> dict[str, Any]:
    model = RobotModel.from_robot("iiwa7")
    rng = np.random.default_rng(seed)
    qs = rng.uniform(model.lower_limit, model.upper_limit, size=(n_poses, model.nv))
    poses = [model.fk(q) for q in qs]
    out: dict[str, Any] = {"robot": "iiwa7", "poses": n_poses, "tol": tol}

    ik = LevenbergMarquardtIK(model, tol=0.5 * tol, seed=seed + 1)
    times, ok, inside = [], [], []
    for T_d in poses:
        t0 = time.perf_counter()
        sol = ik.solve(T_d)
        times.append(time.perf_counter() - t0)
        o, i = _judge(model, sol.q, T_d, tol)
        ok.append(o)
        inside.append(i)
    out["rc2"] = _summary(times, ok, inside)

    try:
        import roboticstoolbox as rtb
    except Exception as exc:  # not installed or not importable: rc2's figures only
        out["ik_LM"] = f"unavailable: {type(exc).__name__}: {exc}"
        return out
    robot = rtb.Robot.URDF(str(model.urdf_path))
    q_check = qs[0]
    fk_gap = float(np.max(np.abs(np.asarray(robot.fkine(q_check, end=model.ee_frame).A) - model.fk(q_check))))
    if fk_gap > 1e-9:
        out["ik_LM"] = f"unusable: its FK of rc2's URDF differs by {fk_gap:.3g}"
        return out
    # ik_LM draws its own restarts inside its C++ extension (not seeded from here)
    # ik_LM stops on E = ½ eᵀe < tol_rtb; |e| < tol/2 <=> E < tol²/8
    tol_rtb = 0.125 * tol * tol
    times, ok, inside = [], [], []
    for T_d in poses:
        t0 = time.perf_counter()
        sol = robot.ik_LM(T_d, end=model.ee_frame, tol=tol_rtb, joint_limits=True)
        times.append(time.perf_counter() - t0)
        o, i = _judge(model, np.asarray(sol[0], dtype=float), T_d, tol)
        ok.append(o)
        inside.append(i)
    out["ik_LM"] = _summary(times, ok, inside)
    out["ratio_median_rc2_over_ik_LM"] = out["rc2"]["median_ms"] / max(out["ik_LM"]["median_ms"], 1e-12)
    out["ratio_mean_rc2_over_ik_LM"] = out["rc2"]["mean_ms"] / max(out["ik_LM"]["mean_ms"], 1e-12)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rc2 bench ik", description=__doc__.splitlines()[0].strip("`"))
    parser.add_argument("--poses", type=int, default=200, help="number of random reachable poses (default 200)")
    parser.add_argument("--seed", type=int, default=2016, help="seed of the poses and of the restarts")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="success: position error [m] + orientation angle [rad] below this (default 1e-6)")
    args = parser.parse_args(argv)
    if args.poses < 1 or not (math.isfinite(args.tol) and args.tol > 0):
        parser.error("--poses must be >= 1 and --tol > 0")
    res = run(args.poses, args.seed, args.tol)
    print(f"IK on iiwa7, {res['poses']} random reachable poses, success = pose within {res['tol']:g} and joints "
          "within the URDF limits")
    print(f"{'solver':10s} {'success':>8s} {'reached':>8s} {'in limits':>9s} {'median ms':>10s} {'mean ms':>9s}")
    for name in ("rc2", "ik_LM"):
        r = res[name]
        if isinstance(r, str):
            print(f"{name:10s} {r}")
            continue
        print(f"{name:10s} {r['success_rate']:8.1%} {r['pose_reached']:8.1%} {r['within_limits']:9.1%} "
              f"{r['median_ms']:10.3f} {r['mean_ms']:9.3f}")
    if "ratio_median_rc2_over_ik_LM" in res:
        print(f"time ratio rc2 / ik_LM: median {res['ratio_median_rc2_over_ik_LM']:.2f}, "
              f"mean {res['ratio_mean_rc2_over_ik_LM']:.2f}")
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
