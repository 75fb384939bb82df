"""Collision detection, isolation and identification on the 7-DOF iiwa7 (002 §20.3.3, eqs. (178)-(182)).

A pure simulation (rc2_sim.physics with a scripted ExternalWrench: a point force on one link) holds
the arm with PD + gravity (derived gains); the momentum residual with the exact model is
r → J_cᵀ F. Oracles: the scripted force and link (ground truth of the simulator), and the
structure of J_c (zero columns beyond the contact link).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import gains as G
from rc2_control.collision import identify_force, isolate, point_jacobian
from rc2_control.laws import Reference, make_law
from rc2_control.model import RobotModel
from rc2_control.residual import MomentumResidual
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import ExternalWrench, Simulation

DT = 1e-3
Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])
K_I = 200.0  # residual gain [1/s]: time constant 5 ms, so r has converged 100 time constants into the contact
THRESHOLD = 0.2  # [N m]: the exact-model residual floor is ~1e-9 N m; the contacts give > 1 N m on their link
IDENTIFY = 0.05  # the 5 %: r lags τ_ext(t) by ~1/K_I while the arm yields to the force

# (link, point [m] and force [N] in the link frame). Joint k turns about the link's z axis: each force has
# a component tangent to that axis at the point, so r_k = (p × F)_z is well above the threshold and the
# isolation is unambiguous (a force through the axis would be isolated to an earlier link, 002 §20.3.3).
CONTACTS = [
    ("lbr_iiwa_link_3", (0.0, 0.06, 0.1), (20.0, 0.0, -10.0)),
    ("lbr_iiwa_link_4", (0.0, 0.05, 0.1), (-15.0, 10.0, 5.0)),
    ("lbr_iiwa_link_5", (0.0, 0.05, 0.1), (18.0, 0.0, 12.0)),
    ("lbr_iiwa_link_7", (0.03, 0.0, 0.02), (0.0, -12.0, 8.0)),
]


@pytest.fixture(scope="module")
def iiwa() -> RobotModel:
    return RobotModel.from_robot("iiwa7")


@pytest.mark.parametrize("link,point,force", CONTACTS)
def test_contact_is_detected_isolated_and_identified(iiwa: RobotModel, link: str, point: tuple[float, ...],
                                                     force: tuple[float, ...]) -> None:
    k = int(link.rsplit("_", 1)[1]) - 1  # joint index that moves the link
    law = make_law("pd_gravity", iiwa, G.derive_gains("pd_gravity", iiwa, Q0, DT))
    ref = Reference.hold(Q0)
    residual = MomentumResidual(iiwa, K_I)
    t_on, t_id = 0.1, 0.6
    detected_at = None
    with Simulation(load_robot_spec("iiwa7").urdf_path, dt=DT, initial_position=tuple(Q0)) as sim:
        sim.set_wrench("push", ExternalWrench(link, force, point, frame="link", start_s=t_on, end_s=1.0))
        residual.step(sim.q, sim.qd, np.zeros(7), DT)
        for _ in range(round(t_id / DT)):
            u = law.step(sim.t, sim.q, sim.qd, ref)
            res = sim.step(u)
            r = residual.step(sim.q, sim.qd, res.effort, DT)
            if sim.t < t_on:
                assert np.max(np.abs(r)) < THRESHOLD, f"false alarm at t = {sim.t}"
            elif detected_at is None and isolate(r, THRESHOLD) is not None:
                detected_at = sim.t
            assert res.wrench.link in ("", link)
        q = sim.q.copy()
    assert detected_at is not None and detected_at - t_on < 0.02  # within 4 residual time constants
    assert isolate(r, THRESHOLD) == k
    assert np.all(np.abs(r[k + 1:]) < 1e-9)  # exactly zero beyond the contact link (J_c columns)
    J_c = point_jacobian(iiwa, q, link, point)
    F_hat = identify_force(J_c, r)
    F = iiwa.fk(q, link)[:3, :3] @ np.asarray(force)  # world force at the end (the link turns slightly)
    sv = np.linalg.svd(J_c, compute_uv=False)
    if link == "lbr_iiwa_link_3":
        # joints 1-3 meet at the shoulder (spherical): a force along the line shoulder -> point makes no
        # joint torque, J_cᵀ has rank 2 and only the projection of F on range(J_c) is identifiable
        assert sv[2] < 1e-9 * sv[0]
        F = np.linalg.pinv(J_c.T, rcond=1e-6) @ (J_c.T @ F)
    else:
        assert sv[2] > 1e-2 * sv[0]  # full rank: the whole force is identifiable
    assert np.linalg.norm(F_hat - F) < IDENTIFY * np.linalg.norm(F)
