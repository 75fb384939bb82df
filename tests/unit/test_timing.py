"""Point-to-point timing laws and multi-joint synchronisation (rc2_planning.timing, rc2_planning.sync).

Oracles: boundary conditions, closed-form peaks (002 §22.4-22.5), continuity by finite differences,
limit compliance and the minimum times of 002 §22.5.2 / §22.5.5.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_planning.sync import make_point_to_point, min_duration, peak_factors, synchronized_trapezoidal
from rc2_planning.timing import (
    BangBang,
    Cubic,
    HalfCosine,
    Quintic,
    RaisedCosine,
    TimingLaw,
    Trapezoidal,
    trapezoidal_min_time,
)

EXACT = 1e-9  # closed-form boundary values: only floating-point round-off of polynomials of O(1) numbers
FD_STEP = 1e-6  # [s] central-difference step for derivative checks
FD_TOL = 1e-5  # central differences with step 1e-6 on O(10) signals: truncation ~1e-11, round-off ~1e-9/1e-6
JUMP_TOL = 1e-4  # continuity across dt = 1e-7 of a signal with slope <= O(100): jump must be below this
PEAK_TOL = 1e-3  # sampled peak (dt = T/20000) vs closed-form peak: relative error O(dt^2) of a smooth max

Q0 = np.array([0.2, -1.0, 0.5])
Q1 = np.array([1.4, 0.5, 0.5])  # third joint does not move


def _fd_check(law: TimingLaw, times: np.ndarray) -> None:
    """qd and qdd equal the central differences of q and qd (the law is self-consistent)."""
    for t in times:
        qp, qdp, _ = law(t + FD_STEP)
        qm, qdm, _ = law(t - FD_STEP)
        _, qd, qdd = law(t)
        np.testing.assert_allclose((qp - qm) / (2 * FD_STEP), qd, atol=FD_TOL)
        np.testing.assert_allclose((qdp - qdm) / (2 * FD_STEP), qdd, atol=FD_TOL * 10)


@pytest.mark.parametrize("shape", ["cubic", "quintic", "raised_cosine", "half_cosine", "trapezoidal", "bang_bang"])
def test_rest_to_rest_boundaries_and_monotone(shape: str) -> None:
    T = 2.0
    law = make_point_to_point(shape, Q0, Q1, T, accel_fraction=0.3, t_start=0.5)
    assert law.t_start == 0.5 and law.t_end == pytest.approx(2.5, abs=EXACT)
    q, qd, _ = law(0.5)
    np.testing.assert_allclose(q, Q0, atol=EXACT)
    np.testing.assert_allclose(qd, 0.0, atol=EXACT)
    q, qd, _ = law(2.5)
    np.testing.assert_allclose(q, Q1, atol=EXACT)
    np.testing.assert_allclose(qd, 0.0, atol=EXACT)
    s = law.sample(dt=1e-3)
    assert s.t[0] == 0.5 and s.t[-1] == 2.5
    # monotone: each joint moves towards its goal only (velocity sign = sign of the displacement)
    sign = np.sign(Q1 - Q0)
    assert np.all(s.qd * sign >= -EXACT)
    assert np.all(np.abs(s.qd[:, 2]) <= EXACT)  # the joint that does not move stays still
    # outside the interval the law holds its ends at rest
    q, qd, qdd = law(-1.0)
    np.testing.assert_allclose(q, Q0, atol=EXACT)
    assert not np.any(qd) and not np.any(qdd)
    q, qd, qdd = law(10.0)
    np.testing.assert_allclose(q, Q1, atol=EXACT)
    assert not np.any(qd) and not np.any(qdd)


@pytest.mark.parametrize("shape", ["cubic", "quintic", "raised_cosine", "half_cosine", "trapezoidal", "bang_bang"])
def test_peaks_match_closed_form(shape: str) -> None:
    """Peak speed cv L / T and acceleration ca L / T^2 (002 eqs. (195), (198), (202)-(204))."""
    T, f = 1.5, 0.2
    law = make_point_to_point(shape, Q0, Q1, T, accel_fraction=f)
    s = law.sample(dt=T / 20000)
    cv, ca = peak_factors(shape, f)
    L = np.abs(Q1 - Q0)
    np.testing.assert_allclose(np.max(np.abs(s.qd), axis=0), cv * L / T, rtol=PEAK_TOL, atol=EXACT)
    np.testing.assert_allclose(np.max(np.abs(s.qdd), axis=0), ca * L / T**2, rtol=PEAK_TOL, atol=EXACT)


def test_quintic_normalised_form_and_derivatives() -> None:
    """Rest-to-rest quintic = q0 + dq (6 s^5 - 15 s^4 + 10 s^3) (002 eq. (198)); cubic (195)."""
    T = 2.0
    quintic = Quintic(Q0, Q1, T)
    cubic = Cubic(Q0, Q1, T)
    for t in np.linspace(0.0, T, 7):
        s = t / T
        np.testing.assert_allclose(quintic(t)[0], Q0 + (Q1 - Q0) * (6 * s**5 - 15 * s**4 + 10 * s**3), atol=EXACT)
        np.testing.assert_allclose(cubic(t)[0], Q0 + (Q1 - Q0) * (3 * s**2 - 2 * s**3), atol=EXACT)
    _fd_check(quintic, np.linspace(0.1, 1.9, 9))
    # quintic accelerations are zero at both ends (continuity with rest), the cubic's are not
    np.testing.assert_allclose(quintic(0.0)[2], 0.0, atol=EXACT)
    np.testing.assert_allclose(quintic(T)[2], 0.0, atol=EXACT)
    assert np.all(np.abs(cubic(0.0)[2][:2]) > 0.1)


def test_boundary_velocities_and_accelerations() -> None:
    v0, v1, a0, a1 = [0.3, -0.2, 0.0], [-0.1, 0.4, 1.0], [1.0, 0.0, -2.0], [0.5, 0.5, 0.5]
    law = Quintic(Q0, Q1, 1.2, v0=v0, v1=v1, a0=a0, a1=a1, t_start=0.3)
    q, qd, qdd = law(0.3)
    np.testing.assert_allclose(np.concatenate([q, qd, qdd]), np.concatenate([Q0, v0, a0]), atol=EXACT)
    q, qd, qdd = law(1.5)
    np.testing.assert_allclose(np.concatenate([q, qd, qdd]), np.concatenate([Q1, v1, a1]), atol=EXACT)
    c = Cubic(Q0, Q1, 1.2, v0=v0, v1=v1)
    np.testing.assert_allclose(c(0.0)[1], v0, atol=EXACT)
    np.testing.assert_allclose(c(1.2)[1], v1, atol=EXACT)
    _fd_check(c, np.linspace(0.1, 1.1, 5))


def test_raised_cosine_is_003_problem_4_2() -> None:
    """003 Problem 4.2: q_i = 0, q_f = 3 rad, t_f = 2 s; qd = k (1 - cos 2 pi t / t_f), k = (q_f - q_i)/t_f = 1.5
    ("k = 1.5, k1 = 0"); peak speed 2k = 3.0 rad/s at t_f/2, zero velocity and acceleration at both ends."""
    law = RaisedCosine(0.0, 3.0, 2.0)
    np.testing.assert_allclose(law.k, [1.5], atol=EXACT)
    _fd_check(law, np.linspace(0.05, 1.95, 9))
    q, qd, qdd = law(1.0)
    assert qd[0] == pytest.approx(3.0, abs=EXACT) and q[0] == pytest.approx(1.5, abs=EXACT) and abs(qdd[0]) <= EXACT
    for t in (0.0, 2.0):
        _, qd, qdd = law(t)
        assert abs(qd[0]) <= EXACT and abs(qdd[0]) <= EXACT  # no acceleration jump at rest
    for t in np.linspace(0.0, 2.0, 9):  # the manual's velocity, point by point
        assert law(t)[1][0] == pytest.approx(1.5 * (1.0 - math.cos(2.0 * math.pi * t / 2.0)), abs=EXACT)
    _, _, qdd = law(0.5)
    assert qdd[0] == pytest.approx(2.0 * math.pi * 3.0 / 4.0, abs=EXACT)  # peak acceleration 2 pi L / T^2


def test_half_cosine_position_law() -> None:
    """q = L (1 - cos(pi t / T)) / 2: peak speed (pi/2) L / T = 2.356 rad/s for L = 3, T = 2, and an acceleration
    jump of (pi^2/2) L / T^2 at both ends (the law 003 Problem 4.2 is not)."""
    law = HalfCosine(0.0, 3.0, 2.0)
    _fd_check(law, np.linspace(0.05, 1.95, 9))
    assert law(1.0)[1][0] == pytest.approx(math.pi / 2 * 1.5, abs=EXACT)
    assert law(0.0)[2][0] == pytest.approx(math.pi**2 / 2 * 3.0 / 4.0, abs=EXACT)


def test_trapezoidal_velocity_continuous_acceleration_bang_coast_bang() -> None:
    law = Trapezoidal.from_duration(Q0, Q1, 2.0, accel_fraction=0.25)
    ta = 0.5
    # velocity continuous at the switches, acceleration jumps by exactly the bang value
    for ts in (ta, 2.0 - ta):
        before, after = law(ts - 1e-7), law(ts + 1e-7)
        np.testing.assert_allclose(before[0], after[0], atol=JUMP_TOL)
        np.testing.assert_allclose(before[1], after[1], atol=JUMP_TOL)
    np.testing.assert_allclose(law(0.25)[2], (Q1 - Q0) / (0.25 * 0.75 * 4.0), atol=EXACT)
    np.testing.assert_allclose(law(1.0)[2], 0.0, atol=EXACT)
    np.testing.assert_allclose(law(1.75)[2], -(Q1 - Q0) / (0.25 * 0.75 * 4.0), atol=EXACT)
    np.testing.assert_allclose(law.breakpoints(), [0.5, 1.5], atol=EXACT)
    _fd_check(law, np.array([0.2, 0.8, 1.2, 1.8]))


def test_trapezoidal_from_limits_is_min_time_and_complies() -> None:
    """002 §22.5.5: T_i = (L a + v^2)/(a v) or bang-bang sqrt(4L/a) (§22.5.2); T = max_i T_i."""
    vmax, amax = np.array([1.0, 2.0, 1.0]), np.array([2.0, 1.0, 3.0])
    law = Trapezoidal.from_limits(Q0, Q1, vmax, amax)
    L = np.abs(Q1 - Q0)
    expected = []
    for i in range(2):
        if L[i] >= vmax[i] ** 2 / amax[i]:
            expected.append((L[i] * amax[i] + vmax[i] ** 2) / (amax[i] * vmax[i]))
        else:
            expected.append(math.sqrt(4 * L[i] / amax[i]))
    assert law.duration == pytest.approx(max(expected), abs=EXACT)
    s = law.sample(dt=1e-3)
    assert np.all(np.abs(s.qd) <= vmax * (1 + 1e-12))
    assert np.all(np.abs(s.qdd) <= amax * (1 + 1e-12))
    np.testing.assert_allclose(s.q[-1], Q1, atol=EXACT)
    # the joint that sets the time uses both limits fully (it is the time-optimal profile)
    slowest = int(np.argmax(expected))
    assert law.peak_acceleration[slowest] == pytest.approx(amax[slowest], rel=1e-9)


def test_min_time_formulas() -> None:
    T, ta = trapezoidal_min_time(3.0, vmax=1.0, amax=2.0)
    assert (T, ta) == (pytest.approx((3 * 2 + 1) / 2.0), pytest.approx(0.5))  # 002 eqs. (205)-(206)
    T, ta = trapezoidal_min_time(0.2, vmax=1.0, amax=2.0)  # cannot reach vmax: bang-bang
    assert T == pytest.approx(math.sqrt(4 * 0.2 / 2.0)) and ta == pytest.approx(T / 2)
    bb = BangBang.from_acceleration([0.0, 0.0], [1.0, 2.0], amax=[4.0, 2.0])
    assert bb.duration == pytest.approx(2.0)  # max(sqrt(4/4), sqrt(8/2))


def test_min_duration_of_shapes_respects_limits() -> None:
    vmax, amax = [1.0, 0.5, 1.0], [3.0, 3.0, 3.0]
    for shape in ("cubic", "quintic", "raised_cosine", "half_cosine", "trapezoidal", "bang_bang"):
        T = min_duration(shape, Q0, Q1, vmax, amax, accel_fraction=0.25)
        s = make_point_to_point(shape, Q0, Q1, T, accel_fraction=0.25).sample(dt=T / 20000)
        peak_v = np.max(np.abs(s.qd) / vmax)
        peak_a = np.max(np.abs(s.qdd) / amax)
        assert max(peak_v, peak_a) <= 1.0 + 1e-9, shape
        assert max(peak_v, peak_a) >= 1.0 - PEAK_TOL, shape  # and it is the minimum: a limit is reached


def test_synchronized_trapezoidal_all_joints_finish_together() -> None:
    law = synchronized_trapezoidal([0.0, 0.0], [2.0, 0.1], vmax=[1.0, 1.0], amax=[1.0, 1.0])
    s = law.sample(dt=1e-3)
    # every joint still moving until near T, and both at rest at exactly T
    assert np.all(np.abs(s.qd[-2]) > 0.0)
    np.testing.assert_allclose(s.q[-1], [2.0, 0.1], atol=EXACT)
    assert law.duration == pytest.approx(3.0)  # joint 0: (2*1 + 1)/1


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Trapezoidal.from_duration_and_velocity(0.0, 1.0, 2.0, vmax=0.4), "vmax too small"),
        (lambda: Trapezoidal.from_duration_and_velocity(0.0, 1.0, 2.0, vmax=1.5), "vmax too big"),
        (lambda: Trapezoidal.from_duration_and_acceleration(0.0, 1.0, 2.0, amax=0.5), "amax too small"),
        (lambda: Trapezoidal.from_duration(0.0, 1.0, 2.0, accel_fraction=0.7), "accel_fraction"),
        (lambda: Quintic(0.0, 1.0, 0.0), "duration"),
        (lambda: Cubic([0.0, 1.0], [1.0], 1.0), "entries"),
        (lambda: Cubic(0.0, float("nan"), 1.0), "finite"),
        (lambda: trapezoidal_min_time(1.0, vmax=0.0, amax=1.0), "vmax"),
    ],
)
def test_infeasible_requests_say_why(build, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        build()


def test_velocity_given_duration_exact_cruise() -> None:
    law = Trapezoidal.from_duration_and_velocity(0.0, 1.0, 2.0, vmax=0.8)
    assert law.peak_velocity[0] == pytest.approx(0.8)
    assert law(2.0)[0][0] == pytest.approx(1.0, abs=EXACT)
    law = Trapezoidal.from_duration_and_acceleration(0.0, 1.0, 2.0, amax=2.0)
    assert law.peak_acceleration[0] == pytest.approx(2.0)
    assert law(2.0)[0][0] == pytest.approx(1.0, abs=EXACT)
