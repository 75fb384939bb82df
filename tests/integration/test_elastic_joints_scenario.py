"""Bag-backed test of config/scenarios/planar_2r_elastic_joints.yaml: elastic joints in the simulator (002
§5.8.3, motor inertia of eq. (49)) regulated by motor-side PD + gravity compensation through the nodes; the link
rings against the springs where the rigid model (M + B_m) under the same law does not.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rc2_control.elastic import ElasticJointRobot, ElasticPdGravity
from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

K, B_M = (400.0, 400.0), (0.5, 0.2)  # the scenario's springs and motor inertias
KP, KD = np.array([200.0, 200.0]), np.array([30.0, 15.0])
Q_D = np.array([0.8, -0.5])
DT = 1e-3
LIMIT = 100.0  # [N m] planar_2r's URDF effort limit (the first steps of the law reach it)
SAME_TOL = 1e-9  # [rad]: pybullet's links = Pinocchio's (measured 9e-16 over 3 s)
REG_TOL = 1e-3  # [rad]: link error at 3 s (measured 3.6e-6) and motor error against θ_d
V_EPS = 0.01  # [rad/s]: velocity reversals are counted where |q̇| exceeds this (numerical zero crossings aside)
RING_FACTOR = 4  # elastic link: 21 reversals in 3 s (measured), the rigid arm 3


def _reversals(Q: np.ndarray) -> int:
    v = np.diff(Q, axis=0) / DT
    total = 0
    for x in v.T:
        s = np.sign(np.where(np.abs(x) > V_EPS, x, 0.0))
        s = s[s != 0]
        total += int(np.count_nonzero(s[1:] != s[:-1]))
    return total


def test_elastic_link_reaches_the_set_point_and_rings_unlike_the_rigid_model(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("planar_2r_elastic_joints")
    assert res.returncode == 0, res.stdout
    js, ms = res.bag.joint_states(), res.bag.joint_states("motor_states")
    assert js.t.size >= 3000 and np.array_equal(np.round(js.t * 1e9), np.round(ms.t[:js.t.size] * 1e9))
    model = RobotModel.from_robot("planar_2r")
    robot = ElasticJointRobot(model, stiffness=K, motor_inertia=B_M)
    law = ElasticPdGravity(robot, KP, KD, Q_D)
    assert law.margin > 0  # λ_min([[K, −K], [−K, K + K_P]]) > α
    # the oracle: the reduced elastic model (Pinocchio) under the same clamped law, and the rigid (M + B_m) arm
    state = (np.zeros(2), np.zeros(2), robot.equilibrium_motor_position(np.zeros(2)), np.zeros(2))
    q, qd = np.zeros(2), np.zeros(2)
    g_d = model.gravity(Q_D)
    Qe, Qr = [state[0]], [q]
    for _ in range(js.t.size - 1):
        state = robot.step(state, np.clip(law.torque(state[2], state[3]), -LIMIT, LIMIT), DT)
        u = np.clip(KP * (Q_D - q) - KD * qd + g_d, -LIMIT, LIMIT)
        qd = qd + DT * np.linalg.solve(robot.rigid_inertia(q), u - model.nle(q, qd))
        q = q + DT * qd
        Qe.append(state[0])
        Qr.append(q)
    Qe_a, Qr_a = np.array(Qe), np.array(Qr)
    assert np.abs(js.position - Qe_a).max() < SAME_TOL
    assert np.abs(js.position[-1] - Q_D).max() < REG_TOL
    assert np.abs(ms.position[js.t.size - 1] - law.theta_d).max() < REG_TOL
    assert _reversals(js.position) >= RING_FACTOR * max(_reversals(Qr_a), 1), (_reversals(js.position),
                                                                               _reversals(Qr_a))
    _plot(js.t, js.position, Qr_a, tmp_path / "elastic_vs_rigid.png")


def _plot(t: np.ndarray, Qe: np.ndarray, Qr: np.ndarray, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    for j, ax in enumerate(axes):
        ax.plot(t, Qe[:, j], label="elastic joints (bag)")
        ax.plot(t, Qr[:, j], "--", label="rigid model (M + B_m)")
        ax.axhline(Q_D[j], color="k", lw=0.5)
        ax.set_ylabel(f"q{j + 1} [rad]")
    axes[0].legend()
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("planar_2r_elastic_joints: motor-side PD + gravity compensation")
    fig.savefig(png, dpi=80)
    plt.close(fig)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
