"""Minimum time under torque limits and uniform time scaling (rc2_planning.mintime).

Oracles: the time-scaling identity of 002 eq. (187) on random-ish motions of the planar 2R arm, and
the pendulum's closed-form minimum time along a bang-coast-bang profile (002 §21.0.4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_planning.mintime import (
    TimeScaled,
    min_time_torque,
    min_time_uniform_scaling,
    peak_effort_ratio,
    scaled_torque,
    torques_along,
)
from rc2_planning.timing import Quintic, Trapezoidal

EXACT = 1e-9  # identities between two evaluations of the same polynomials/rnea: round-off only
TORQUE_EXACT = 1e-8  # [N m] rnea on O(100) N m torques: round-off only
BISECTION_TOL = 1e-6  # [s] tolerance given to the bisection
CLOSED_FORM_TOL = 1e-5  # [s] bisection tol 1e-6 + one-sided breakpoint sampling (1e-9 T) of the switch

# pendulum of config/robots/pendulum.urdf: m = 10 kg, l = 2 m, CoM at l/2, I about the joint m l^2 / 3
M_P, L_P, G = 10.0, 2.0, 9.81
I_P = M_P * L_P**2 / 3.0
TAU_MAX = 200.0  # [N m] URDF effort limit


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


@pytest.fixture(scope="module")
def pendulum() -> RobotModel:
    return RobotModel.from_robot("pendulum")


def test_time_scaling_kinematics(arm: RobotModel) -> None:
    """q_s(t) = q(t/k), qd_s = qd/k, qdd_s = qdd/k^2 (002 eqs. (184)-(186), k there = 1/k here)."""
    base = Quintic([0.1, -0.3], [1.2, 0.9], 1.5, v0=[0.2, 0.0], a1=[0.0, 1.0])
    for k in (0.5, 1.7, 3.0):
        scaled = TimeScaled(base, k)
        assert scaled.duration == pytest.approx(k * 1.5)
        for t in np.linspace(0.0, k * 1.5, 9):
            q, qd, qdd = base(t / k)
            qs, qds, qdds = scaled(t)
            np.testing.assert_allclose(qs, q, atol=EXACT)
            np.testing.assert_allclose(qds, qd / k, atol=EXACT)
            np.testing.assert_allclose(qdds, qdd / k**2, atol=EXACT)


def test_time_scaling_torque_identity(arm: RobotModel) -> None:
    """tau_s = (tau - g)/k^2 + g (002 eq. (187)) along a motion of the 2R arm."""
    base = Quintic([0.1, -0.3], [1.2, 0.9], 1.0)
    for k in (0.7, 2.5):
        ts, tau = torques_along(arm, base, samples=41)
        _, tau_s = torques_along(arm, TimeScaled(base, k), samples=41)
        q = base.evaluate(ts)[0]
        g = np.array([arm.gravity(qi) for qi in q])
        np.testing.assert_allclose(tau_s, scaled_torque(tau, g, k), atol=TORQUE_EXACT)


def test_pendulum_min_time_matches_closed_form(pendulum: RobotModel) -> None:
    """Swing-up 0 -> pi, bang-coast-bang with phases T/4: max |tau| = I a + m g (l/2) sin(q(T/4)).

    With f = 1/4, a = pi / (f (1 - f) T^2) and q(T/4) = pi f / (2 (1 - f)) = pi/6; in the coast the
    torque is gravity only (<= 98.1 N m), in the last phase |tau| <= I a. So the minimum time is
    T* = sqrt(pi I / (f (1 - f) (tau_max - m g (l/2) sin(pi/6)))) (002 §21.0.4: the acceleration term
    dominates and peaks together with gravity at the end of the first phase).
    """
    f = 0.25
    t_star = math.sqrt(math.pi * I_P / (f * (1 - f) * (TAU_MAX - M_P * G * L_P / 2 * math.sin(math.pi / 6))))

    def family(T: float) -> Trapezoidal:
        return Trapezoidal.from_duration(0.0, math.pi, T, accel_fraction=f)

    res = min_time_torque(pendulum, family, tol=BISECTION_TOL)
    assert res.duration == pytest.approx(t_star, abs=CLOSED_FORM_TOL)
    assert res.peak_ratio <= 1.0
    assert res.peak_ratio == pytest.approx(1.0, abs=1e-5)  # the limit is reached (T is minimal)
    # a slightly faster motion breaks the limit
    assert peak_effort_ratio(pendulum, family(res.duration * 0.999)) > 1.0
    # closed form by scaling agrees with the bisection
    exact = min_time_uniform_scaling(pendulum, family(3.0))
    assert exact.duration == pytest.approx(t_star, abs=CLOSED_FORM_TOL)
    assert exact.peak_ratio == pytest.approx(1.0, abs=1e-9)


def test_min_time_two_joint_agrees_with_scaling(arm: RobotModel) -> None:
    base = Quintic([0.0, 0.0], [1.5, -1.0], 1.0)
    limits = np.array([30.0, 10.0])
    res = min_time_torque(arm, lambda T: Quintic([0.0, 0.0], [1.5, -1.0], T), effort_limit=limits)
    exact = min_time_uniform_scaling(arm, base, effort_limit=limits)
    assert res.duration == pytest.approx(exact.duration, abs=CLOSED_FORM_TOL)
    _, tau = torques_along(arm, res.law)
    assert np.all(np.abs(tau) <= limits * (1 + 1e-9))


def test_gravity_beyond_limit_is_refused(pendulum: RobotModel) -> None:
    """Holding the pendulum horizontal needs 98.1 N m: a 50 N m limit can never be met."""
    with pytest.raises(ValueError, match="gravity"):
        min_time_torque(pendulum, lambda T: Quintic(0.0, math.pi / 2, T), effort_limit=[50.0])
    with pytest.raises(ValueError, match="gravity"):
        min_time_uniform_scaling(pendulum, Quintic(0.0, math.pi / 2, 1.0), effort_limit=[50.0])


def test_bad_scale_refused() -> None:
    with pytest.raises(ValueError, match="k"):
        TimeScaled(Quintic(0.0, 1.0, 1.0), 0.0)
