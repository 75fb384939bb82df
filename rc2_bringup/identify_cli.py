"""``rc2 identify BAG --robot NAME``: dynamic parameter identification from a recorded bag.

    rc2 identify BAG --robot NAME [--topic /joint_states] [--cutoff HZ] [--friction]
                     [--validate BAG2] [--skip-s S]

Reads the JointState topic (positions and the applied actuator torque, ``effort``), identifies the
robot's base parameters by weighted least squares (:func:`rc2_control.identification.identify`) and
prints one row per base parameter: estimate, standard deviation, the value of the URDF (the "true"
base parameter of the simulated robot) and the relative error; then the regressor's condition number
and the residual's standard deviation per joint. With ``--validate`` the torque prediction error on a
second bag is printed too.

The simulator's effort at state k+1 is the torque applied during step k → k+1 (docs/architecture.md),
so the torque of state k is the effort of the next message.

References:
    002 §6 (linear parametrisation, minimal parameters, identification).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import numpy.typing as npt

from rc2_bringup.bagio import BagError, open_bag
from rc2_control.identification import Identification, identify, prediction_error
from rc2_control.model import RobotModel

FloatArray = npt.NDArray[np.float64]
PROG = "rc2 identify"


def load_samples(path: str, model: RobotModel, topic: str, skip_s: float) -> tuple[float, FloatArray, FloatArray]:
    """(dt, q (N, n), τ (N, n)) from a bag, joints in the model's order, τ_k = effort_{k+1}.

    Raises:
        BagError: unreadable bag, missing joints, irregular sampling or NaNs.
    """
    with open_bag(path) as bag:
        js = bag.joint_states(topic)
    missing = [j for j in model.joint_names if j not in js.names]
    if missing:
        raise BagError(f"{path}: {topic} has no joint(s) {missing} (it names {list(js.names)})")
    cols = [js.names.index(j) for j in model.joint_names]
    order = np.argsort(js.stamp_ns, kind="stable")
    t = js.t[order]
    q = js.position[order][:, cols]
    eff = js.effort[order][:, cols]
    keep = t >= t[0] + skip_s
    t, q, eff = t[keep], q[keep], eff[keep]
    if t.shape[0] < 100:
        raise BagError(f"{path}: only {t.shape[0]} samples on {topic}")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > 0.01 * dt:
        raise BagError(f"{path}: {topic} is not sampled at a constant period (median {dt} s)")
    q, tau = q[:-1], eff[1:]
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tau))):
        raise BagError(f"{path}: {topic} has missing positions or efforts")
    return dt, q, tau


def table(ident: Identification, model: RobotModel) -> str:
    """The estimate against the URDF's base parameters, one row per parameter."""
    true = ident.base.values(model.parameters())
    if ident.friction:
        true = np.concatenate([true, np.full(model.nv, np.nan)])
    width = max(len(n) for n in ident.names)
    lines = [f"{'parameter'.ljust(width)}  {'estimate':>11s}  {'std':>9s}  {'URDF':>11s}  {'error':>9s}  {'rel':>7s}"]
    scale = max(1e-12, float(np.abs(true[np.isfinite(true)]).max(initial=1.0)))
    for name, est, std, tr in zip(ident.names, ident.fit.estimate, ident.fit.std, true):
        if np.isfinite(tr):
            rel = f"{100 * abs(est - tr) / abs(tr):6.2f}%" if abs(tr) > 1e-6 * scale else "-"
            lines.append(f"{name.ljust(width)}  {est:11.5g}  {std:9.2g}  {tr:11.5g}  {est - tr:9.2g}  {rel:>7s}")
        else:
            lines.append(f"{name.ljust(width)}  {est:11.5g}  {std:9.2g}  {'-':>11s}  {'-':>9s}  {'-':>7s}")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description="identify the base dynamic parameters from a bag "
                                                             "(002 §6): weighted least squares, condition number")
    parser.add_argument("bag", help="bag directory (or .mcap / .db3 file)")
    parser.add_argument("--robot", required=True, help="robot name (config/robots) or URDF path")
    parser.add_argument("--topic", default="/joint_states", help="JointState topic (default /joint_states)")
    parser.add_argument("--cutoff", type=float, default=5.0, help="low-pass cut-off for q and tau [Hz] (default 5)")
    parser.add_argument("--friction", action="store_true", help="also identify viscous friction per joint")
    parser.add_argument("--validate", metavar="BAG2", help="bag of another trajectory: torque prediction error")
    parser.add_argument("--skip-s", type=float, default=0.0, help="ignore the first seconds of each bag [s]")
    args = parser.parse_args(argv)
    try:
        model = RobotModel.from_robot(args.robot)
        dt, q, tau = load_samples(args.bag, model, args.topic, args.skip_s)
        ident = identify(model, dt, q, tau, cutoff_hz=args.cutoff, friction=args.friction)
        print(f"{model.name}: {ident.samples} samples at {1 / dt:.0f} Hz, {ident.base.count} base parameters "
              f"(of {model.parameters().shape[0]} standard ones)")
        print(table(ident, model))
        print(f"condition number of the weighted regressor: {ident.fit.condition_number:.3g}")
        print("residual std per joint [N m]: " + ", ".join(f"{s:.3g}" for s in ident.fit.sigma))
        if args.validate:
            dt2, q2, tau2 = load_samples(args.validate, model, args.topic, args.skip_s)
            err, rms = prediction_error(ident, model, dt2, q2, tau2, args.cutoff)
            print("validation: RMS torque error per joint [N m]: "
                  + ", ".join(f"{e:.3g} ({100 * e / max(r, 1e-12):.2f}% of RMS {r:.3g})" for e, r in zip(err, rms)))
    except (BagError, ValueError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
