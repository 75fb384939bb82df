"""``rc2 bench collision``: residual-based collision detection measured on the pybullet core (no ROS).

The planar_3r arm tracks a fast multi-sine joint motion (computed torque) in ``rc2_sim.physics.Simulation``
at 1 kHz. Measured in one run:

- free motion (``--free-s`` sim seconds): residual noise floor (max |r_i|) and false alarms per minute
  with the exact model at fixed thresholds, and with a 5 % mass error at thresholds calibrated on the
  first half of the run (:func:`rc2_control.collision.calibrate_thresholds`) and evaluated on the
  second half; the textbook ``euler`` discretisation for comparison;
- a batch of scripted collisions (every link x several force magnitudes x random onsets and
  directions normal to the link): detection delay (median, max), isolation accuracy, and the error of
  the force identified at the known contact point 100 ms after onset;
- the detector's compute time per sample (residual + detection).

References:
    002 §20 eqs. (175)-(182), §20.3.3.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from rc2_control.collision import CollisionDetector, calibrate_thresholds, identify_force, point_jacobian
from rc2_control.model import RobotModel
from rc2_control.residual import MomentumResidual
from rc2_sim.physics import ExternalWrench, Simulation

FloatArray = npt.NDArray[np.float64]
ROBOT = "planar_3r"
DT = 1e-3  # [s]
GAIN = 100.0  # residual K_I [1/s]
Q_CENTER = np.array([0.4, 0.8, -0.6])  # [rad]
# multi-sine reference: non-commensurate frequencies so the arm keeps visiting new states
AMPS = np.array([[0.55, 0.3], [0.6, 0.35], [0.65, 0.4]])  # [rad]; peak joint speed ~8 rad/s < the 10 rad/s limit
FREQS = np.array([[0.37, 0.91], [0.53, 1.13], [0.71, 1.37]])  # [Hz]
KP, KD = 400.0, 40.0  # computed-torque gains [1/s^2, 1/s] (critically damped, 20 rad/s)


def reference(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    w = 2 * np.pi * FREQS
    q = Q_CENTER + np.sum(AMPS * np.sin(w * t), axis=1)
    qd = np.sum(AMPS * w * np.cos(w * t), axis=1)
    qdd = -np.sum(AMPS * w**2 * np.sin(w * t), axis=1)
    return q, qd, qdd


@dataclass
class Run:
    t: FloatArray
    q: FloatArray
    qd: FloatArray
    tau: FloatArray  # applied torque of the interval ending at each sample (row 0 unused)


def simulate(model: RobotModel, duration_s: float, wrench: ExternalWrench | None = None) -> Run:
    steps = round(duration_s / DT)
    sim = Simulation(model.urdf_path, dt=DT, initial_position=tuple(reference(0.0)[0]))
    try:
        sim.reset(reference(0.0)[0], reference(0.0)[1])
        if wrench is not None:
            sim.set_wrench("bench", wrench)
        Q, V, TAU = [sim.q.copy()], [sim.qd.copy()], [np.zeros(sim.n)]
        for k in range(steps):
            q_ref, qd_ref, qdd_ref = reference(k * DT)  # computed torque (002 eq. (87))
            a = qdd_ref + KP * (q_ref - sim.q) + KD * (qd_ref - sim.qd)
            u = model.inverse_dynamics(sim.q, sim.qd, a)
            res = sim.step(u)
            Q.append(sim.q.copy())
            V.append(sim.qd.copy())
            TAU.append(res.effort.copy())
    finally:
        sim.close()
    t: FloatArray = np.arange(steps + 1, dtype=float) * DT
    return Run(t, np.array(Q), np.array(V), np.array(TAU))


def residuals(model: RobotModel, run: Run, scheme: str = "consistent") -> FloatArray:
    res = MomentumResidual(model, GAIN, scheme=scheme)
    out = [res.step(run.q[0], run.qd[0], run.tau[0], DT)]
    out += [res.step(run.q[k], run.qd[k], run.tau[k], DT) for k in range(1, len(run.t))]
    return np.array(out)


def false_alarms_per_min(R: FloatArray, t: FloatArray, thresholds: FloatArray) -> float:
    """Detection episodes (rising edges, no latch, hysteresis 0.5) per minute of the data."""
    det = CollisionDetector(thresholds, R.shape[1], release_ratio=0.5)
    edges = sum(1 for tk, rk in zip(t, R) if (s := det.step(float(tk), rk)).changed and s.detected)
    return 60.0 * edges / max(float(t[-1] - t[0]), DT)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench collision", description=__doc__.split("\n\n")[0])
    ap.add_argument("--free-s", type=float, default=60.0, help="sim seconds of collision-free motion (60)")
    ap.add_argument("--trials", type=int, default=3, help="collisions per (link, force) pair (3)")
    ap.add_argument("--threshold", type=float, default=1.0, help="exact-model threshold [N m] (1.0)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    rng = np.random.default_rng(args.seed)
    model = RobotModel.from_robot(ROBOT)
    wrong = model.with_mass_scale(1.05)
    n = model.nv
    out = sys.stdout.write

    # --- free motion
    w0 = time.perf_counter()
    free = simulate(model, args.free_s)
    sim_wall = time.perf_counter() - w0
    out(f"rc2 bench collision: {ROBOT}, {1 / DT:.0f} Hz, K_I = {GAIN:g} 1/s, multi-sine motion up to "
        f"{np.abs(free.qd).max():.2f} rad/s; {args.free_s:g} s free motion simulated in {sim_wall:.1f} s wall\n\n")
    th_exact = np.full(n, args.threshold)
    R_exact = residuals(model, free)
    R_euler = residuals(model, free, "euler")
    R_wrong = residuals(wrong, free)
    half = len(free.t) // 2
    th_cal = calibrate_thresholds(R_wrong[:half], factor=1.5, min_threshold=args.threshold)
    out("free motion                    max|r| per joint [N m]            thresholds [N m]      false alarms/min\n")
    rows = [("exact model, consistent", R_exact, th_exact, slice(None)),
            ("exact model, euler scheme", R_euler, th_exact, slice(None)),
            ("5 % mass error, fixed th", R_wrong, th_exact, slice(None)),
            ("5 % mass error, calibrated", R_wrong, th_cal, slice(half, None))]
    for name, R, th, sl in rows:
        fa = false_alarms_per_min(R[sl], free.t[sl], th)
        mx = np.max(np.abs(R[sl]), axis=0)
        out(f"  {name:28s} {np.array2string(mx, precision=3):32s} {np.array2string(th, precision=3):22s}"
            f" {fa:.2f}\n")
    out("  (calibrated: thresholds from the first half, 1.5 x max|r|, at least the fixed threshold; "
        "evaluated on the second half)\n\n")

    # --- compute time per sample
    res = MomentumResidual(model, GAIN)
    det = CollisionDetector(th_exact, n)
    m = min(len(free.t), 5000)
    c0 = time.perf_counter()
    for k in range(m):
        det.step(free.t[k], res.step(free.q[k], free.qd[k], free.tau[k], DT))
    per_sample_us = 1e6 * (time.perf_counter() - c0) / m
    q, qd = free.q[m // 2], free.qd[m // 2]
    c0 = time.perf_counter()
    for _ in range(1000):
        model.inertia(q)
        model.nle(q, qd)
    pin_us = 1e6 * (time.perf_counter() - c0) / 1000
    out(f"compute: residual + detection {per_sample_us:.1f} us/sample (of which Pinocchio M(q) + n(q, qd) "
        f"{pin_us:.1f} us); budget at 1 kHz: 1000 us\n\n")

    # --- scripted collisions
    links = ["link1", "link2", "link3"]
    forces = [5.0, 10.0, 20.0]  # [N]
    delays: dict[str, list[float]] = {"exact": [], "5% mass": []}
    correct = {"exact": 0, "5% mass": 0}
    missed = {"exact": 0, "5% mass": 0}
    id_err: list[float] = []
    total = 0
    for li, link in enumerate(links):
        for fmag in forces:
            for _ in range(args.trials):
                onset = float(rng.uniform(0.3, 0.7))
                point = np.array([float(rng.uniform(0.3, 0.5)), 0.0, 0.0])  # along the link [m]
                sign = float(rng.choice([-1.0, 1.0]))
                # normal to the link in the x-z plane, rotating with it: link frame z axis
                wrench = ExternalWrench(link, (0.0, 0.0, sign * fmag), tuple(point), frame="link",
                                        start_s=onset, end_s=onset + 0.3)
                run = simulate(model, onset + 0.15, wrench)
                total += 1
                for label, mdl, th in (("exact", model, th_exact), ("5% mass", wrong, th_cal)):
                    R = residuals(mdl, run)
                    d = CollisionDetector(th, n, min_duration_s=0.0)
                    states = [d.step(float(tk), rk) for tk, rk in zip(run.t, R)]
                    first = next((s for s in states if s.detected), None)
                    if first is None or first.onset_s is None or first.onset_s < onset:
                        missed[label] += 1
                        continue
                    delays[label].append(first.onset_s - onset)
                    iso = next(s.isolated_joint for s in states[::-1] if s.detected)
                    correct[label] += int(iso == li)
                    if label == "exact":
                        k = round((onset + 0.1) / DT)
                        T = model.fk(run.q[k - 1], link)
                        F_true = T[:3, :3] @ np.array([0.0, 0.0, sign * fmag])
                        Jc = point_jacobian(model, run.q[k - 1], link, point)
                        F_hat = identify_force(Jc, R[k])
                        id_err.append(float(np.linalg.norm(F_hat - F_true) / fmag))
    out(f"scripted collisions: {total} (links {', '.join(links)} x forces {forces} N x {args.trials} random "
        "onsets/points/directions, force normal to the link)\n")
    for label in delays:
        dl = np.array(delays[label]) * 1e3
        hit = len(dl)
        med = f"{np.median(dl):.1f}" if hit else "-"
        mx = f"{np.max(dl):.1f}" if hit else "-"
        out(f"  {label:8s} detected {hit}/{total}, delay median {med} ms, max {mx} ms, isolation correct "
            f"{correct[label]}/{hit}\n")
    if id_err:
        out(f"  identification at the known point, 100 ms after onset (exact model): relative force error "
            f"median {100 * np.median(id_err):.2f} %, max {100 * np.max(id_err):.2f} %\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
