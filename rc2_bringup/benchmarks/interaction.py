"""``rc2 bench interaction``: per-tick cost of the interaction laws next to pinocchio.rnea, and hybrid force settling.

1. Every interaction law (rc2_control.laws.interaction) is stepped on planar_2r states along a
   reference with a measured wrench; its median time per step is printed as a multiple of one
   ``pinocchio.rnea`` call timed in the same run. The simulator's step with the explicit contact
   model and the F/T sensor read-out is timed next to a free-space step.
2. 003 Problem 9.10 run without ROS (hybrid force/velocity control, planar_2r, explicit compliant
   plane of 5000 N/m at 45 deg through o_e(0) = [1, 0], desired force -50 N along y_c, velocity
   0.1 m/s along x_c): the force settling times (last time |λ - λ_d| leaves the 2 % and 1 % bands)
   and the largest velocity error after 1 s.

The last line is JSON: ``{"rnea_us": ..., "laws": {name: {"us", "ratio"}}, "sim": {...}, "hybrid": {...}}``.

References:
    002 §17-18 (impedance, hybrid force/velocity control); 003 Problems 9.9-9.10.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from rc2_control.laws import LAWS, Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.contact import Environment, ForceTorqueSensor, Surface
from rc2_sim.physics import Simulation

INTERACTION_LAWS = ("active_compliance", "impedance_natural", "impedance", "admittance", "force_control",
                    "parallel_force_position", "hybrid_force_velocity", "force_impedance")


def _median_us(fn: Callable[[int], object], steps: int, repeats: int) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            fn(k)
        runs.append((time.perf_counter() - t0) / steps * 1e6)
    return float(np.median(runs))


def bench_laws(steps: int = 500, repeats: int = 5, seed: int = 0) -> dict[str, object]:
    """Time each interaction law against pinocchio.rnea on planar_2r (random states, a wrench measured)."""
    model = RobotModel.from_robot("planar_2r")
    n = model.nv
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1.0, 1.0, (steps, n)) + np.array([0.3, -1.2])
    QD = rng.uniform(-1.0, 1.0, (steps, n))
    W = rng.uniform(-20.0, 20.0, (steps, 6))
    pmodel = pin.buildModelFromUrdf(str(model.urdf_path))
    pdata = pmodel.createData()
    rnea_us = _median_us(lambda k: pin.rnea(pmodel, pdata, Q[k], QD[k], QD[k]), steps, repeats)
    x0 = model.fk(np.array([0.3, -1.2]))[:3, 3]
    laws: dict[str, dict[str, float]] = {}
    for name in INTERACTION_LAWS:
        law = make_law(name, model, LAWS[name].Gains())
        ref = Reference(n)
        ref.x = x0.copy()
        ref.xd[:] = (0.05, 0.0, 0.02)

        def one(k: int, law=law, ref=ref) -> object:  # type: ignore[no-untyped-def]
            ref.wrench = W[k]
            return law.step(k * 1e-3, Q[k], QD[k], ref)

        us = _median_us(one, steps, repeats)
        laws[name] = {"us": round(us, 2), "ratio": round(us / rnea_us, 1)}
    return {"rnea_us": round(rnea_us, 2), "laws": laws}


def _p910_start() -> np.ndarray:
    c2 = (1.0 - 1.0 - 0.36) / (2 * 0.6)
    q2 = -math.acos(c2)
    return np.array([-math.atan2(0.6 * math.sin(q2), 1.0 + 0.6 * math.cos(q2)), q2])


def bench_sim(steps: int = 500) -> dict[str, float]:
    """Time of one Simulation step in free space and with the explicit contact + F/T read-out [us]."""
    urdf = load_robot_spec("planar_2r").urdf_path
    q0 = _p910_start()
    plane = Surface("plane", "plane", position=(1.005, 0.0, 0.0), rpy=(0.0, -math.pi / 2, 0.0), stiffness=5000.0)
    out: dict[str, float] = {}
    for key, env in (("free_us", None), ("contact_ft_us", Environment((plane,)))):
        with Simulation(urdf, initial_position=q0.tolist(), environment=env, ft_sensor=ForceTorqueSensor("tip")) as sim:
            g = sim.gravity_torque(q0)

            def one(k: int, sim: Simulation = sim, env: Environment | None = env, g: np.ndarray = g) -> object:
                if env is not None:
                    sim.ft_wrench()
                return sim.step(g)

            out[key] = round(_median_us(one, steps, 3), 2)
    return out


def run_hybrid_p910(duration: float = 2.5) -> dict[str, float]:
    """003 P9.10 closed without ROS; returns settling times and the velocity error."""
    model = RobotModel.from_robot("planar_2r")
    urdf = load_robot_spec("planar_2r").urdf_path
    alpha, v_max, ramp, lam_d = math.pi / 4, 0.1, 0.5, -50.0
    q0 = _p910_start()
    plane = Surface("plane", "plane", position=(1.0, 0.0, 0.0), rpy=(0.0, -alpha, 0.0), stiffness=5000.0)
    # the task's velocity profile from the gains (cosine ramp to v_max over `ramp`), as a scenario would give it
    g = LAWS["hybrid_force_velocity"].Gains(contact_rpy=(0.0, -alpha, 0.0), force=(lam_d,), stiffness=5000.0,
                                            velocity=(v_max,), ramp_s=ramp)
    law = make_law("hybrid_force_velocity", model, g)
    ref = Reference(2)
    ref.x = model.fk(q0)[:3, 3]
    x_c = plane.rotation[:, 0]
    n = plane.rotation[:, 2]
    T, LAM, EV = [], [], []
    t0 = time.perf_counter()
    with Simulation(urdf, initial_position=q0.tolist(), environment=Environment((plane,)),
                    ft_sensor=ForceTorqueSensor("tip")) as sim:
        for _ in range(round(duration / sim.dt)):
            t = sim.t
            v = 0.5 * v_max * (1 - math.cos(math.pi * t / ramp)) if t < ramp else v_max
            ref.wrench = sim.ft_wrench()
            u = law.step(t, sim.q, sim.qd, ref)
            f = sum((c.force for c in sim.current_contacts()), np.zeros(3))
            T.append(t)
            LAM.append(-float(f @ n))
            EV.append(v - float(x_c @ (model.jacobian(sim.q)[:3] @ sim.qd)))
            sim.step(u)
    wall_s = time.perf_counter() - t0
    t_arr, lam, ev = np.array(T), np.array(LAM), np.array(EV)

    def settle(band: float) -> float:
        """Time after which |λ - λ_d| <= band |λ_d| for good (inf if it never settles within the run)."""
        out = np.nonzero(np.abs(lam - lam_d) > band * abs(lam_d))[0]
        if not out.size:
            return 0.0
        return float(t_arr[out[-1] + 1]) if out[-1] + 1 < t_arr.size else math.inf

    return {"settling_2pct_s": round(settle(0.02), 3), "settling_1pct_s": round(settle(0.01), 3),
            "final_force_N": round(float(lam[-1]), 4),
            "max_velocity_error_after_1s": float(np.abs(ev[t_arr >= 1.0]).max()), "wall_s": round(wall_s, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 bench interaction",
                                 description=__doc__.split("\n")[0] if __doc__ else "")
    ap.add_argument("--steps", type=int, default=500, help="law steps per timing run")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs (the median is reported)")
    ap.add_argument("--duration", type=float, default=2.5, help="sim seconds of the 003 P9.10 run")
    args = ap.parse_args(argv)
    res = bench_laws(args.steps, args.repeats)
    sim = bench_sim(args.steps)
    hyb = run_hybrid_p910(args.duration)
    sys.stdout.write(f"planar_2r: pinocchio.rnea {res['rnea_us']} us\n  {'law':26s} {'us/step':>9s} {'x RNEA':>8s}\n")
    laws = res["laws"]
    assert isinstance(laws, dict)
    for name, v in laws.items():
        sys.stdout.write(f"  {name:26s} {v['us']:9.1f} {v['ratio']:8.1f}\n")
    sys.stdout.write(f"simulation step: free {sim['free_us']} us, explicit contact + F/T read-out "
                     f"{sim['contact_ft_us']} us\n")
    sys.stdout.write(f"003 P9.10 hybrid: force settles within 2 % at {hyb['settling_2pct_s']} s, within 1 % at "
                     f"{hyb['settling_1pct_s']} s, final {hyb['final_force_N']} N; velocity error after 1 s "
                     f"<= {hyb['max_velocity_error_after_1s']:.2e} m/s\n")
    sys.stdout.write(json.dumps({**res, "sim": sim, "hybrid": hyb}) + "\n")
    return 0


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
