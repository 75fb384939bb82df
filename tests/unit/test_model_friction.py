"""The joint friction model: tau_f = -Fv qd - Fc tanh(qd / v_s) (002 eqs. (47), (48), sign smoothed)."""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_core.friction import DEFAULT_COULOMB_SMOOTHING, Friction

EXACT_TOL = 1e-12  # a handful of flops on O(1) numbers


def test_viscous_friction_of_001() -> None:
    """001 Task 1.2: free swing with joint friction 0.1 N m s/rad -> tau_f = -0.1 qd."""
    f = Friction([0.1, 0.1])
    qd = np.array([2.0, -0.5])
    assert np.allclose(f.torque(qd), [-0.2, 0.05], atol=EXACT_TOL, rtol=0)
    assert f.dissipated_power(qd) == pytest.approx(0.1 * (4.0 + 0.25), abs=EXACT_TOL)


def test_coulomb_friction_tends_to_the_sign_law() -> None:
    """002 eq. (48): -Fc sign(qd) away from zero; 0 at rest; odd; smooth across zero."""
    f = Friction([0.0, 0.0], [1.5, 0.5])
    far = 100 * DEFAULT_COULOMB_SMOOTHING  # tanh(100) = 1 to double precision
    assert np.allclose(f.torque([far, -far]), [-1.5, 0.5], atol=EXACT_TOL, rtol=0)
    assert np.allclose(f.torque([0.0, 0.0]), [0.0, 0.0], atol=0, rtol=0)
    qd = np.array([0.3 * DEFAULT_COULOMB_SMOOTHING, -0.7 * DEFAULT_COULOMB_SMOOTHING])
    assert np.allclose(f.torque(qd), -f.torque(-qd), atol=EXACT_TOL, rtol=0)
    assert f.torque(qd)[0] == pytest.approx(-1.5 * np.tanh(0.3), abs=EXACT_TOL)


def test_friction_always_dissipates() -> None:
    f = Friction([0.2, 0.05, 0.0], [0.3, 0.0, 1.0], smoothing=0.05)
    rng = np.random.default_rng(11)
    for _ in range(20):
        assert f.dissipated_power(rng.normal(size=3)) >= 0.0


def test_free_swing_with_friction_loses_energy() -> None:
    """2R free swing (001 Task 1.2): with viscous friction the energy T + U decreases by the dissipated work."""
    model = RobotModel.from_robot("planar_2r")
    f = Friction([0.1, 0.1])
    dt, q, qd = 1e-4, np.array([0.0, 0.0]), np.zeros(2)
    e0 = model.kinetic_energy(q, qd) + model.potential_energy(q)
    work = 0.0
    for _ in range(5000):  # 0.5 s
        qd = qd + dt * model.forward_dynamics(q, qd, f.torque(qd))
        q = q + dt * qd
        work += dt * f.dissipated_power(qd)
    e1 = model.kinetic_energy(q, qd) + model.potential_energy(q)
    assert work > 0.01, "the arm swung: friction did measurable work"
    # semi-implicit Euler's energy error is O(dt): about 0.4 mJ here (dt = 1e-4 s, ~15 J of kinetic energy);
    # 5 mJ is 1 % of the ~0.49 J friction dissipates, so a missing or doubled friction term fails
    assert abs((e0 - e1) - work) < 5e-3 * max(1.0, work)


@pytest.mark.parametrize(
    "args, message",
    [
        (([-0.1],), "viscous friction must be finite and >= 0"),
        (([0.1, 0.1], [0.2]), "coulomb friction has 1 entries but viscous friction has 2"),
        (([0.1], [float("nan")]), "coulomb friction must be finite"),
        (([0.1], [0.1], 0.0), "smoothing velocity must be > 0"),
    ],
)
def test_bad_coefficients_are_refused(args: tuple, message: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ValueError, match=message):
        Friction(*args)


def test_wrong_velocity_size() -> None:
    with pytest.raises(ValueError, match=r"qd: expected shape \(2,\)"):
        Friction.zero(2).torque([1.0, 2.0, 3.0])
    assert Friction.zero(2).is_zero and not Friction([0.0, 0.1]).is_zero
