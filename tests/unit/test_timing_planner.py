"""Goal planning with validation (rc2_planning.planner): the pure core of the trajectory_planner node."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_planning.planner import LIMIT_SLACK, GoalRejected, Limits, Planner

EXACT = 1e-9  # samples of closed-form laws: round-off only
LIMIT_TOL = 1e-6  # a minimum-time plan touches its binding limit: sampled peak within this of the limit (ratio)


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def _limits(model: RobotModel, acc: float | None = None) -> Limits:
    return Limits(model.lower_limit, model.upper_limit, model.velocity_limit,
                  None if acc is None else np.full(model.nv, acc), model.effort_limit)


def test_min_time_point_to_point_touches_a_limit(arm: RobotModel) -> None:
    planner = Planner(arm, "trapezoidal", _limits(arm, acc=5.0), sample_period_s=1e-3, minimize_time=True,
                      accel_fraction=0.3)
    plan = planner.plan_joint([0.0, 0.0], [2.0, -1.0], duration=10.0)  # duration ignored
    # 002 §22.5.5 with the shape's factors: T = max(cv L / vmax, sqrt(ca L / amax)) = sqrt(2 / (0.3 * 0.7) * 2 / 5)
    assert plan.duration == pytest.approx(math.sqrt(2.0 / (0.3 * 0.7 * 5.0)), abs=EXACT)
    assert np.max(np.abs(plan.samples.qdd)) == pytest.approx(5.0, rel=LIMIT_TOL)
    np.testing.assert_allclose(plan.samples.q[-1], [2.0, -1.0], atol=EXACT)
    assert plan.peak_effort <= 1.0


def test_waypoints_min_time_by_uniform_scaling(arm: RobotModel) -> None:
    """Waypoints without times: spread over 1 s, then scaled (002 eq. (187)) to the binding limit."""
    planner = Planner(arm, "spline", _limits(arm, acc=4.0), sample_period_s=1e-3, minimize_time=True)
    pts = np.array([[0.5, 0.2], [1.0, -0.4], [0.2, 0.1]])
    plan = planner.plan_waypoints([0.0, 0.0], pts, None)
    peak_v = np.max(np.abs(plan.samples.qd) / arm.velocity_limit)
    peak_a = np.max(np.abs(plan.samples.qdd) / 4.0)
    assert max(peak_v, peak_a) <= 1.0 + LIMIT_SLACK  # the planner's own acceptance bound
    assert max(peak_v, peak_a) >= 1.0 - 1e-3  # 1 ms sampling of the peak of a smooth signal
    # waypoints keep their order and are passed exactly, at uniformly scaled times
    k = plan.duration / 3.0
    for i, p in enumerate(pts, start=1):
        j = int(np.argmin(np.abs(plan.samples.t - k * i)))
        np.testing.assert_allclose(plan.samples.q[j], p, atol=2e-3)  # sample within 0.5 ms of the knot


def test_parabolic_blend_plan_starts_at_zero(arm: RobotModel) -> None:
    planner = Planner(arm, "parabolic_blend", _limits(arm), sample_period_s=1e-3, blend_time_s=0.2)
    plan = planner.plan_waypoints([0.0, 0.0], [[0.5, 0.5], [1.0, 0.0]], [1.0, 2.0])
    assert plan.samples.t[0] == 0.0 and plan.duration == pytest.approx(2.2)
    np.testing.assert_allclose(plan.samples.q[0], 0.0, atol=EXACT)
    np.testing.assert_allclose(plan.samples.q[-1], [1.0, 0.0], atol=EXACT)
    np.testing.assert_allclose(plan.samples.qd[[0, -1]], 0.0, atol=EXACT)


@pytest.mark.parametrize(
    ("call", "reason"),
    [
        (lambda p: p.plan_joint([0.0, 0.0], [1.0, math.nan], 1.0), "NaN"),
        (lambda p: p.plan_joint([0.0, 0.0], [1.0], 1.0), "expected 2"),
        (lambda p: p.plan_joint([0.0, 0.0], [7.0, 0.0], 1.0), "joint limits"),
        (lambda p: p.plan_joint([0.0, 0.0], [0.0, 0.0], 1.0), "nothing to plan"),
        (lambda p: p.plan_joint([0.0, 0.0], [6.0, 0.0], 0.5), "velocity limit"),
        (lambda p: p.plan_cartesian([0.0, 0.0], [1.0, 0.5, 0.0], 1.0), "unreachable"),  # off the x-z plane
        (lambda p: p.plan_waypoints([0.0, 0.0], [[1.0, 0.0]], [1.0]), "waypoints need"),
    ],
)
def test_invalid_goals_refused_with_reason(arm: RobotModel, call, reason: str) -> None:  # type: ignore[no-untyped-def]
    planner = Planner(arm, "quintic", _limits(arm), sample_period_s=0.01)
    with pytest.raises(GoalRejected, match=reason):
        call(planner)


def test_effort_limit_refusal_and_min_time(arm: RobotModel) -> None:
    """A fast large motion exceeds 100 N m; minimize_time lengthens it to touch the effort limit."""
    lim = Limits(arm.lower_limit, arm.upper_limit, None, None, np.array([30.0, 10.0]))
    with pytest.raises(GoalRejected, match="effort limit"):
        Planner(arm, "quintic", lim, 1e-3).plan_joint([0.0, 0.0], [1.5, 1.0], 0.3)
    plan = Planner(arm, "quintic", lim, 1e-3, minimize_time=True).plan_joint([0.0, 0.0], [1.5, 1.0], 0.3)
    assert plan.peak_effort <= 1.0 + LIMIT_SLACK  # 1 ms samples vs the 2001-sample bisection grid
    assert plan.peak_effort >= 1.0 - 1e-3  # 1 ms samples of the bisection's 2001-sample optimum
