"""Multi-point trajectories: cubic splines (003 Problem 4.4) and parabolic blends (003 Problem 4.6).

Oracles: passing through the waypoints, boundary conditions, C2 continuity at every knot (splines),
C1 continuity and the corner distance dv dt / 8 (blends), derivative consistency.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_planning.multipoint import CubicSpline, ParabolicBlend

EXACT = 1e-9  # linear-system solution of O(1) data: round-off only
JUMP_DT = 1e-8  # [s] half-width of the window across a knot for continuity checks
JUMP_TOL = 1e-5  # a continuous signal with slope <= O(100) changes less than this across 2e-8 s
FD_STEP = 1e-6  # [s]
FD_TOL = 1e-4  # central differences (truncation O(h^2 q''') ~ 1e-10, round-off ~ 1e-10 / 1e-6)

# 003 Problem 4.4-style data: four points of one joint, plus a second joint
TIMES = np.array([0.0, 1.0, 2.0, 4.0])
POINTS = np.array([[0.0, 1.0], [2.0 * np.pi / 3, 0.5], [np.pi / 4, -0.5], [np.pi / 2, 0.0]])


def _jumps(law, times, deriv):  # type: ignore[no-untyped-def]
    return np.array([np.max(np.abs(law(t + JUMP_DT)[deriv] - law(t - JUMP_DT)[deriv])) for t in times])


@pytest.mark.parametrize("boundary", ["natural", "clamped", "virtual"])
def test_spline_passes_waypoints_with_continuous_acceleration(boundary: str) -> None:
    s = CubicSpline(TIMES, POINTS, boundary=boundary, v0=[0.1, 0.0], v1=[0.0, -0.2], a0=[0.5, 0.0], a1=0.0)
    for t, p in zip(TIMES, POINTS):
        np.testing.assert_allclose(s(t)[0], p, atol=EXACT)
    interior = s.knots[1:-1]
    assert np.all(_jumps(s, interior, 0) < JUMP_TOL)
    assert np.all(_jumps(s, interior, 1) < JUMP_TOL)
    assert np.all(_jumps(s, interior, 2) < 10 * JUMP_TOL)  # qdd has slope |6 c3| <= O(100)
    _, qd0, qdd0 = s(0.0)
    _, qd1, qdd1 = s(4.0)
    if boundary == "natural":
        np.testing.assert_allclose(np.concatenate([qdd0, qdd1]), 0.0, atol=EXACT)
    else:
        np.testing.assert_allclose(qd0, [0.1, 0.0], atol=EXACT)
        np.testing.assert_allclose(qd1, [0.0, -0.2], atol=EXACT)
    if boundary == "virtual":
        np.testing.assert_allclose(qdd0, [0.5, 0.0], atol=EXACT)
        np.testing.assert_allclose(qdd1, [0.0, 0.0], atol=EXACT)
        assert s.knots.size == TIMES.size + 2  # the two virtual points of 003 Problem 4.4


def test_spline_derivatives_consistent() -> None:
    s = CubicSpline(TIMES, POINTS)
    for t in (0.3, 0.7, 1.4, 3.1):
        qp, qdp, _ = s(t + FD_STEP)
        qm, qdm, _ = s(t - FD_STEP)
        _, qd, qdd = s(t)
        np.testing.assert_allclose((qp - qm) / (2 * FD_STEP), qd, atol=FD_TOL)
        np.testing.assert_allclose((qdp - qdm) / (2 * FD_STEP), qdd, atol=FD_TOL)


def test_natural_spline_of_a_line_is_the_line() -> None:
    """Points on a straight line q = 1 + 2t: the natural spline is that line (zero acceleration)."""
    t = np.array([0.0, 0.5, 1.7, 3.0])
    s = CubicSpline(t, 1.0 + 2.0 * t, boundary="natural")
    for tt in np.linspace(0.0, 3.0, 13):
        q, qd, qdd = s(tt)
        assert q[0] == pytest.approx(1.0 + 2.0 * tt, abs=EXACT)
        assert qd[0] == pytest.approx(2.0, abs=EXACT)
        assert qdd[0] == pytest.approx(0.0, abs=EXACT)


def test_spline_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="increasing"):
        CubicSpline([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="times given"):
        CubicSpline([0.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        CubicSpline([0.0, 1.0, 2.0], [0.0, np.nan, 2.0])
    with pytest.raises(ValueError, match="boundary"):
        CubicSpline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], boundary="periodic")


def test_parabolic_blend_structure() -> None:
    """003 Problem 4.6: blends of 0.2 s; ends exact at rest, interior corners cut by dv dt / 8."""
    dtb = 0.2
    t = np.array([0.1, 1.0, 2.0, 3.9])
    b = ParabolicBlend(t, POINTS, dtb)
    assert b.t_start == pytest.approx(0.0) and b.t_end == pytest.approx(4.0)
    q, qd, _ = b(b.t_start)
    np.testing.assert_allclose(q, POINTS[0], atol=EXACT)
    np.testing.assert_allclose(qd, 0.0, atol=EXACT)
    q, qd, _ = b(b.t_end)
    np.testing.assert_allclose(q, POINTS[-1], atol=EXACT)
    np.testing.assert_allclose(qd, 0.0, atol=EXACT)
    vel = np.vstack([np.zeros(2), np.diff(POINTS, axis=0) / np.diff(t)[:, None], np.zeros(2)])
    for k in range(1, 3):
        # 003: b_k0 = q_k + (qd_{k,k+1} - qd_{k-1,k}) dt_k / 8 is the position at the knot time
        np.testing.assert_allclose(b(t[k])[0], POINTS[k] + (vel[k + 1] - vel[k]) * dtb / 8, atol=EXACT)
        # mid-segment: on the straight line through the two waypoints with the segment velocity
        mid = 0.5 * (t[k] + t[k + 1])
        np.testing.assert_allclose(b(mid)[1], vel[k + 1], atol=EXACT)
        np.testing.assert_allclose(b(mid)[0], POINTS[k] + vel[k + 1] * (mid - t[k]), atol=EXACT)
    # position and velocity continuous at every blend boundary (C1)
    interior = b.knots[1:-1]
    assert np.all(_jumps(b, interior, 0) < JUMP_TOL)
    assert np.all(_jumps(b, interior, 1) < JUMP_TOL)


def test_parabolic_blend_overlap_refused() -> None:
    with pytest.raises(ValueError, match="overlap"):
        ParabolicBlend([0.0, 0.1, 1.0], [0.0, 1.0, 2.0], 0.3)
