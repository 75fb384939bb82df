"""``rc2 bench torque_norms``: torque envelopes of the three torque norms and the LQ law on a long trajectory.

planar_3r in a horizontal plane (zero gravity, as the arm of 002 §3's comparison lies on a table) tracks
a 0.2 m circle at 0.25 Hz with each law of ``rc2_control/laws/torque_redundancy.py`` in the pure
simulator (``rc2_sim.physics.Simulation``, 1 kHz, no ROS). Printed side by side: the torque envelope
max |τ| in consecutive windows, the largest joint speed (the undamped self-motion) and the task error
after the start transient; the last column is each law's envelope after the first window over the
M⁻²-weighted one's.

References:
    002 §3 (the three torque norms: the plain one "can lead to torque oscillations" on long trajectories),
    §3.1 (eqs. (22)-(25)).
"""

from __future__ import annotations

import argparse
import itertools
import sys

import numpy as np

from rc2_control.laws import Reference, make_law
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

LAWS = ("torque_min_norm", "torque_min_norm_minv2", "torque_min_norm_minv", "torque_lq")
Q0 = (0.3, 1.0, 0.8)  # [rad]
RADIUS, OMEGA, DT = 0.2, 2 * np.pi * 0.25, 1e-3  # [m], [rad/s], [s]


def run(law_name: str, duration_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(applied torques (N, 3), task errors (N, 2), joint speeds (N, 3)) of one law."""
    model = RobotModel.from_robot("planar_3r").with_gravity((0.0, 0.0, 0.0))
    law = make_law(law_name, model)
    ref = Reference(3)
    p0 = model.fk(np.array(Q0))[:3, 3]
    n = round(duration_s / DT)
    taus, errs, qds = np.zeros((n, 3)), np.zeros((n, 2)), np.zeros((n, 3))
    with Simulation(load_robot_spec("planar_3r").urdf_path, dt=DT, gravity=(0.0, 0.0, 0.0),
                    initial_position=Q0) as sim:
        for k in range(n):
            c, s = np.cos(OMEGA * k * DT), np.sin(OMEGA * k * DT)
            ref.x = p0 + RADIUS * np.array([c - 1.0, 0.0, s])
            ref.xd = RADIUS * OMEGA * np.array([-s, 0.0, c])
            ref.xdd = -RADIUS * OMEGA**2 * np.array([c, 0.0, s])
            res = sim.step(law.step(k * DT, sim.q, sim.qd, ref))
            taus[k], errs[k], qds[k] = res.effort, law.task_error, sim.qd  # type: ignore[attr-defined]
    return taus, errs, qds


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="rc2 bench torque_norms",
                                     description=__doc__.splitlines()[0].split(": ", 1)[1])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds per law (default 20)")
    parser.add_argument("--windows", type=int, default=5, help="number of envelope windows (default 5)")
    args = parser.parse_args(argv)
    rows = {}
    for name in LAWS:
        taus, errs, qds = run(name, args.duration)
        parts = np.array_split(np.abs(taus), args.windows)
        rows[name] = ([float(p.max()) for p in parts], float(np.abs(qds).max()), float(np.abs(errs[1000:]).max()))
    edges = np.linspace(0.0, args.duration, args.windows + 1)
    head = "  ".join(f"{f'{a:.0f}-{b:.0f} s':>10s}" for a, b in itertools.pairwise(edges))
    print(f"max |tau| [N m] per window (URDF limit 100 N m), planar_3r circle r = {RADIUS} m at 0.25 Hz, no gravity")
    print(f"{'law':24s}  {head}  {'max|qd|':>8s}  {'task err':>9s}  {'vs Minv2':>8s}")
    ref_env = max(rows["torque_min_norm_minv2"][0][1:])
    for name, (env, qd_max, err) in rows.items():
        cells = "  ".join(f"{v:10.3g}" for v in env)
        print(f"{name:24s}  {cells}  {qd_max:8.3g}  {err:9.2e}  {max(env[1:]) / ref_env:8.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
