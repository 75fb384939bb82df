"""Trial bookkeeping of repetitive learning (002 §13.5): rc2_control.laws.learning.TrialSchedule and the
controller's ``trials.*`` checks (the trial period must be the law's)."""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.laws.learning import TrialSchedule


def test_trial_ends_one_period_after_its_first_state_and_reports_its_rms_error() -> None:
    s = TrialSchedule(1.0)
    step = 1_000_000  # 1 ms in ns
    assert not s.ended(0)  # no trial started yet
    s.start(5 * step)
    for k in range(1000):
        assert not s.ended(5 * step + k * step)
        s.add(np.array([0.3, -0.4]))  # |e|² = 0.25 over two joints: RMS 0.5/sqrt(2)
    assert s.ended(5 * step + 1000 * step)
    assert s.finish() == pytest.approx(0.5 / np.sqrt(2.0), rel=1e-12)
    assert s.trial == 2 and s.start_ns == -1 and s.finish() == 0.0  # an empty trial reports 0
    with pytest.raises(ValueError):
        TrialSchedule(0.0)


def test_controller_refuses_a_trial_period_other_than_the_laws() -> None:
    from rc2_control.nodes.controller_node import validate_parameters

    base = {"law": "repetitive_learning", "robot": "planar_2r", "gains.period_s": 1.0, "gains.kd": [30.0, 10.0],
            "gains.kp": [100.0, 50.0]}
    validate_parameters({**base, "trials.period_s": 1.0}, ["joint1", "joint2"])
    with pytest.raises(ValueError, match=r"trials\.period_s"):
        validate_parameters({**base, "trials.period_s": 2.0}, ["joint1", "joint2"])
    # a law without a stored trial (pd_gravity) may run trials of any length
    validate_parameters({"law": "pd_gravity", "robot": "planar_2r", "trials.period_s": 2.0}, ["joint1", "joint2"])


def test_simulation_reset_restores_the_initial_state_exactly_and_repeats_the_same_motion() -> None:
    """Trials rely on sim/reset (Simulation.reset): q and q̇ come back bit for bit, and the same commands
    then give the same states bit for bit (pybullet keeps no other state between steps)."""
    from rc2_core.robots import load_robot_spec
    from rc2_sim.physics import Simulation

    q0 = (-0.5, 0.8)
    cmds = [np.array([10.0 * np.sin(0.01 * k), -3.0]) for k in range(300)]
    with Simulation(load_robot_spec("planar_2r").urdf_path, initial_position=q0, viscous_friction=(0.1,)) as sim:
        runs = []
        for _ in range(2):
            sim.reset()
            assert np.array_equal(sim.q, np.array(q0)) and np.array_equal(sim.qd, np.zeros(2))
            Q = []
            for u in cmds:
                sim.step(u)
                Q.append(np.concatenate([sim.q, sim.qd]))
            runs.append(np.array(Q))
        assert np.ptp(runs[0][:, 0]) > 0.1
        assert np.array_equal(runs[0], runs[1])
