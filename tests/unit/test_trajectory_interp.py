"""Trajectory interpolation (rc2_control.trajectory): Hermite segments, hold, validation, tolerances.

Properties rather than copied numbers: each segment meets its end points in position, velocity and
acceleration; the polynomials' derivatives agree with finite differences. 002 section 22.4.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.trajectory import Trajectory, TrajectoryError, order_joints, per_joint_tolerance, violated

EXACT_TOL = 1e-9  # polynomial evaluation at a knot: rounding only
FD_H = 1e-6  # finite-difference step [s]
FD_TOL = 1e-5  # central differences of a smooth polynomial with h = 1e-6


def sample(tr: Trajectory, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q, qd, qdd = np.zeros(tr.n), np.zeros(tr.n), np.zeros(tr.n)
    tr.sample(t, q, qd, qdd)
    return q, qd, qdd


POINTS = dict(times=[0.0, 1.0, 2.5], positions=[[0.0, 1.0], [1.0, 0.0], [0.5, 2.0]],
              velocities=[[0.0, 0.0], [0.5, -1.0], [0.0, 0.0]], accelerations=[[0.0, 0.0], [1.0, 2.0], [0.0, 0.0]])


@pytest.mark.parametrize("kind", ["linear", "cubic", "quintic"])
def test_segments_meet_their_knots(kind: str) -> None:
    vel = POINTS["velocities"] if kind != "linear" else None
    acc = POINTS["accelerations"] if kind == "quintic" else None
    tr = Trajectory(POINTS["times"], POINTS["positions"], vel, acc, start_time=10.0)
    assert tr.kind == kind
    for i, t in enumerate(POINTS["times"]):
        for side in (-1e-12, 1e-12):
            q, qd, qdd = sample(tr, 10.0 + t + side)
            np.testing.assert_allclose(q, POINTS["positions"][i], atol=1e-8)
            if kind != "linear" and 0 < i < 2:
                np.testing.assert_allclose(qd, POINTS["velocities"][i], atol=1e-8)
            if kind == "quintic" and 0 < i < 2:
                np.testing.assert_allclose(qdd, POINTS["accelerations"][i], atol=1e-6)


@pytest.mark.parametrize("kind", ["cubic", "quintic"])
def test_derivatives_match_finite_differences(kind: str) -> None:
    acc = POINTS["accelerations"] if kind == "quintic" else None
    tr = Trajectory(POINTS["times"], POINTS["positions"], POINTS["velocities"], acc)
    for t in (0.3, 1.7, 2.2):
        qp, qdp, _ = sample(tr, t + FD_H)
        qm, qdm, _ = sample(tr, t - FD_H)
        _, qd, qdd = sample(tr, t)
        np.testing.assert_allclose((qp - qm) / (2 * FD_H), qd, atol=FD_TOL)
        np.testing.assert_allclose((qdp - qdm) / (2 * FD_H), qdd, atol=FD_TOL * 10)


def test_rest_to_rest_cubic_is_the_classic_polynomial() -> None:
    """002 section 22.4.1: q(s) = q0 + (q1 - q0)(3 s^2 - 2 s^3), s = t/T."""
    tr = Trajectory([0.0, 2.0], [[0.0], [1.0]], [[0.0], [0.0]])
    for t in (0.2, 0.9, 1.5):
        s = t / 2.0
        q, _, _ = sample(tr, t)
        assert abs(q[0] - (3 * s**2 - 2 * s**3)) < EXACT_TOL


def test_holds_the_last_point_and_starts_from_the_start_state() -> None:
    tr = Trajectory([1.0], [[1.0, 2.0]], [[0.0, 0.0]], start_time=5.0, start_state=([0.0, 0.0], [0.0, 0.0]))
    assert tr.times.tolist() == [0.0, 1.0]
    q, qd, qdd = sample(tr, 100.0)
    np.testing.assert_array_equal(q, [1.0, 2.0])
    np.testing.assert_array_equal(qd, [0.0, 0.0])
    np.testing.assert_array_equal(qdd, [0.0, 0.0])
    q, _, _ = sample(tr, 4.0)  # before the start: the start state
    np.testing.assert_array_equal(q, [0.0, 0.0])
    assert tr.end_time == 6.0


@pytest.mark.parametrize(("kwargs", "text"), [
    (dict(times=[0.0, 1.0], positions=[[0.0, 1.0]]), "expected 2 points"),
    (dict(times=[0.0, 1.0], positions=[[0.0], [1.0]], velocities=[[0.0]]), "velocities: expected 2 points"),
    (dict(times=[0.0, 1.0, 1.0], positions=[[0.0], [1.0], [2.0]]), "increase strictly: point 2"),
    (dict(times=[0.0, 2.0, 1.0], positions=[[0.0], [1.0], [2.0]]), "increase strictly"),
    (dict(times=[-1.0], positions=[[0.0]]), "negative"),
    (dict(times=[0.0], positions=[[np.nan]]), "NaN"),
    (dict(times=[], positions=[]), "no points"),
    (dict(times=[1.0], positions=[[0.0]], accelerations=[[0.0]]), "without velocities"),
])
def test_malformed_trajectories_are_rejected_clearly(kwargs, text) -> None:
    with pytest.raises(TrajectoryError, match=text):
        Trajectory(**kwargs)


def test_joint_ordering_and_name_errors() -> None:
    assert order_joints(["b", "a"], ["a", "b"]) == [1, 0]
    with pytest.raises(TrajectoryError, match=r"unknown joints \['c'\]"):
        order_joints(["a", "c"], ["a", "b"])
    with pytest.raises(TrajectoryError, match=r"lacks joints \['b'\]"):
        order_joints(["a"], ["a", "b"])
    with pytest.raises(TrajectoryError, match="repeated"):
        order_joints(["a", "a"], ["a", "b"])


def test_tolerances() -> None:
    tol = per_joint_tolerance((0.1, 0.0), 2, "path_tolerance")
    assert tol[0] == 0.1 and np.isinf(tol[1])  # 0 = not checked, as in ros2_control
    assert np.isinf(per_joint_tolerance((), 3, "x")).all()
    assert violated(np.array([0.05, 5.0]), tol) == -1
    assert violated(np.array([-0.2, 0.0]), tol) == 0
    with pytest.raises(ValueError, match="expected 1 or 2"):
        per_joint_tolerance((0.1, 0.1, 0.1), 2, "goal_tolerance")


def test_circle_reference_is_consistent() -> None:
    from rc2_control.trajectory import circle_reference

    c = np.array([0.9, 0.0, 0.5])
    x, xd, xdd = np.zeros(3), np.zeros(3), np.zeros(3)
    circle_reference(0.0, c, 0.2, 2.0, "xz", x, xd, xdd)
    np.testing.assert_allclose(x, [1.1, 0.0, 0.5], atol=EXACT_TOL)
    for t in (0.3, 1.1):
        circle_reference(t, c, 0.2, 2.0, "xz", x, xd, xdd)
        assert abs(np.linalg.norm(x - c) - 0.2) < EXACT_TOL
        xp, xm, v = np.zeros(3), np.zeros(3), np.zeros(3)
        circle_reference(t + FD_H, c, 0.2, 2.0, "xz", xp, v, v.copy())
        circle_reference(t - FD_H, c, 0.2, 2.0, "xz", xm, v, v.copy())
        np.testing.assert_allclose((xp - xm) / (2 * FD_H), xd, atol=FD_TOL)
        np.testing.assert_allclose(xdd, -(2 * np.pi / 2.0) ** 2 * (x - c), atol=EXACT_TOL)
    with pytest.raises(ValueError, match="two distinct"):
        circle_reference(0.0, c, 0.2, 2.0, "xx", x, xd, xdd)
