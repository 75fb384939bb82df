"""``rc2 bench mobile``: odometry drift (m per m travelled) per method and Ts against the exact kinematic truth.

The ``diffdrive`` base (r = 0.05 m, d = 0.3 m) of the kinematic simulator (``rc2_sim.mobile``) is the
ground truth; odometry (``rc2_control.mobile.Odometry``) integrates its wheel encoder increments
sampled every Ts with Euler (003 eq. (11.83)), 2nd-order Runge-Kutta ((11.84)) and the exact
solution ((11.85)). Measured in one run, for each Ts:

- ``zoh``: commands held over each Ts (a lockstep controller at Ts): loops of varying curvature
  v = 0.5 m/s, omega = 0.4 + 1.2 sin(2 pi t / 7.3) rad/s sampled at Ts (not a closed curve, so errors
  do not cancel at the end); the exact method must be at rounding level;
- ``continuous``: the same commands varying smoothly inside each Ts (the simulator at 1 kHz, encoders
  read every Ts): no method is exact any more;
- ``dynamic``: the same loops on the ``dynamic`` mode (the URDF in pybullet, wheel motors with the
  URDF effort limit, friction mu = 1 and 0.3) at Ts = 0.01 s: wheel slip (encoder path / true path - 1)
  and the drift of each odometry method against pybullet's base pose;
- ``posture``: closed-loop posture regulation (003 (11.81)-(11.82)) from (-1, 1, 0) fed back from the
  odometric estimate, as in Figs. S11.5-S11.6 (Ts = 0.01 s and 0.1 s): the true final distance to the goal.

Drift = final position error / path length; max = largest position error along the run / path length.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from rc2_control.mobile import ODOMETRY_METHODS, MobileReference, Odometry, PostureRegulation
from rc2_sim.mobile import DynamicMobileBase, MobileBase

SIM_DT = 1e-3  # [s] simulator step of the continuous case


def commands(t: float) -> tuple[float, float]:
    """Loops of varying curvature: constant speed, biased sinusoidal turn rate (the path does not close)."""
    return 0.5, 0.4 + 1.2 * math.sin(2 * math.pi * t / 7.3)


def drift_run(method: str, ts: float, duration: float, continuous: bool) -> tuple[float, float, float]:
    """(final error / distance, max error / distance, distance [m]) of one odometry run."""
    base = MobileBase.from_robot("diffdrive")
    odo = Odometry(base.config.wheel_radius, base.config.axle_length, method)
    prev = base.wheel_position.copy()
    n = round(duration / ts)
    sub = round(ts / SIM_DT) if continuous else 1
    worst = 0.0
    for k in range(n):
        for j in range(sub):
            t = k * ts + j * (ts / sub)
            v, w = commands(t if continuous else k * ts)
            base.step(v, w, ts / sub)
        d = base.wheel_position - prev
        prev = base.wheel_position.copy()
        odo.update(float(d[0]), float(d[1]))
        worst = max(worst, float(np.hypot(*(odo.q[:2] - base.q[:2]))))
    final = float(np.hypot(*(odo.q[:2] - base.q[:2])))
    return final / odo.distance, worst / odo.distance, odo.distance


def dynamic_run(friction: float, ts: float, duration: float) -> tuple[float, dict[str, float]]:
    """(slip = encoder path / true path - 1, drift per odometry method) on the dynamic base."""
    base = DynamicMobileBase("diffdrive", friction=friction)
    try:
        odos = {m: Odometry(base.config.wheel_radius, base.config.axle_length, m, base.q) for m in ODOMETRY_METHODS}
        prev, q_prev, true_path = base.wheel_position.copy(), base.q.copy(), 0.0
        for k in range(round(duration / ts)):
            base.step(*commands(k * ts), ts)
            d = base.wheel_position - prev
            prev = base.wheel_position.copy()
            for o in odos.values():
                o.update(float(d[0]), float(d[1]))
            true_path += float(np.hypot(*(base.q[:2] - q_prev[:2])))
            q_prev = base.q.copy()
        enc_path = odos["exact"].distance
        drift = {m: float(np.hypot(*(o.q[:2] - base.q[:2]))) / true_path for m, o in odos.items()}
        return enc_path / true_path - 1.0, drift
    finally:
        base.close()


def posture_run(method: str, ts: float, duration: float) -> tuple[float, float]:
    """(true final distance to the goal [m], final odometric error [m]) under odometric feedback."""
    base = MobileBase.from_robot("diffdrive", (-1.0, 1.0, 0.0))
    odo = Odometry(base.config.wheel_radius, base.config.axle_length, method, (-1.0, 1.0, 0.0))
    law, ref = PostureRegulation(), MobileReference()
    prev = base.wheel_position.copy()
    for _ in range(round(duration / ts)):
        v, w = law.step(0.0, odo.q, ref)
        base.step(v, w, ts)  # wheel saturation of the URDF (20 rad/s) applies
        d = base.wheel_position - prev
        prev = base.wheel_position.copy()
        odo.update(float(d[0]), float(d[1]))
    return float(np.hypot(*base.q[:2])), float(np.hypot(*(odo.q[:2] - base.q[:2])))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench mobile", description=__doc__.splitlines()[0].split(": ", 1)[-1])
    ap.add_argument("--duration", type=float, default=40.0, help="sim seconds per drift run (default 40)")
    ap.add_argument("--ts", type=float, nargs="+", default=[0.001, 0.01, 0.05, 0.1],
                    help="sampling times to compare [s] (default 0.001 0.01 0.05 0.1)")
    ap.add_argument("--quick", action="store_true", help="a short run (10 s, Ts 0.01 and 0.1; 2 s dynamic)")
    args = ap.parse_args(argv)
    duration, tss = (10.0, [0.01, 0.1]) if args.quick else (args.duration, args.ts)
    t0 = time.perf_counter()
    out = sys.stdout
    out.write(f"odometry drift against the exact kinematic ground truth ({duration:g} s of loops, v = 0.5 m/s)\n")
    out.write(f"{'case':11s} {'Ts [s]':>7s} " + " ".join(f"{m + ' drift':>18s} {'max':>9s}" for m in ODOMETRY_METHODS)
              + "   euler/rk2 (max)\n")
    for case in ("zoh", "continuous"):
        for ts in tss:
            row, drifts = [], {}
            for m in ODOMETRY_METHODS:
                drift, worst, _dist = drift_run(m, ts, duration, case == "continuous")
                drifts[m] = worst
                row.append(f"{drift:18.3e} {worst:9.2e}")
            ratio = drifts["euler"] / drifts["runge_kutta"] if drifts["runge_kutta"] > 0 else math.inf
            out.write(f"{case:11s} {ts:7.3f} " + " ".join(row) + f"   {ratio:9.3g}\n")
    t_dyn = 2.0 if args.quick else min(duration, 20.0)
    out.write(f"\ndynamic mode (pybullet, URDF effort limits), Ts = 0.01 s, {t_dyn:g} s of the same loops:\n")
    out.write(f"{'friction':>8s} {'slip':>10s} " + " ".join(f"{m + ' drift':>18s}" for m in ODOMETRY_METHODS) + "\n")
    for mu in (1.0, 0.3):
        slip, dyn_drift = dynamic_run(mu, 0.01, t_dyn)
        out.write(f"{mu:8.2f} {slip:10.2e} " + " ".join(f"{dyn_drift[m]:18.3e}" for m in ODOMETRY_METHODS) + "\n")
    out.write("\nposture regulation (003 (11.81)-(11.82)) from (-1, 1, 0) with odometric feedback, 10 s:\n")
    out.write(f"{'Ts [s]':>7s} " + " ".join(f"{m + ' |p| true':>22s} {'odo err':>9s}" for m in ODOMETRY_METHODS) + "\n")
    for ts in (0.01, 0.1):
        cells = []
        for m in ODOMETRY_METHODS:
            dist, err = posture_run(m, ts, 10.0)
            cells.append(f"{dist:22.3e} {err:9.2e}")
        out.write(f"{ts:7.3f} " + " ".join(cells) + "\n")
    out.write(f"\n({time.perf_counter() - t0:.1f} s wall)\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
