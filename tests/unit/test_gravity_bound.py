"""Certified bound on the gravity gradient α = max_q ||∂g/∂q||₂ (002 eq. (76)) against a fine global search.

Oracle: Pinocchio's own analytic derivative of the generalized gravity (``computeGeneralizedGravityDerivatives``
on a model built here from the URDF, independent of the bound's code), maximised over the configuration
space by a grid over the joint ranges followed by a local pattern search from the best grid points. The
bound must never be below what the search finds, and must be tight: exact for planar revolute arms
(every entry bound is reached with the arm stretched horizontally), within a stated factor otherwise.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from rc2_control.laws.regulation import gravity_gradient_bound
from rc2_control.model import RobotModel

SEED = 20261215
# The search's own accuracy: the pattern search stops at a step of 1e-6 rad; a smooth maximum is then
# located to ~1e-12 relative in value. 1e-9 leaves room for round-off in the 2-norm of the gradient.
SEARCH_TOL = 1e-9


def _alpha(pm: pin.Model, pd: pin.Data, q: np.ndarray) -> float:
    return float(np.linalg.norm(pin.computeGeneralizedGravityDerivatives(pm, pd, q), 2))


def global_search(robot: str, per_joint: int, n_random: int = 0, starts: int = 6) -> float:
    """max_q ||∂g/∂q||₂ over the joint ranges (clipped to [-pi, pi]: g is 2pi-periodic in a revolute joint)."""
    model = RobotModel.from_robot(robot)
    pm = pin.buildModelFromUrdf(str(model.urdf_path))
    pd = pm.createData()
    lo = np.maximum(np.asarray(model.lower_limit, dtype=float), -np.pi)
    hi = np.minimum(np.asarray(model.upper_limit, dtype=float), np.pi)
    n = model.nv
    rng = np.random.default_rng(SEED)
    if per_joint:
        axes = [np.linspace(lo[j], hi[j], per_joint) for j in range(n)]
        cands = np.array(list(itertools.product(*axes)))
    else:
        cands = np.zeros((0, n))
    if n_random:
        cands = np.vstack([cands, lo + (hi - lo) * rng.random((n_random, n))])
    values = np.array([_alpha(pm, pd, q) for q in cands])
    best = float(values.max())
    for k in np.argsort(values)[::-1][:starts]:  # pattern search (coordinate steps, halving) from the best ones
        q, v, step = cands[k].copy(), float(values[k]), 0.1
        while step > 1e-6:
            improved = False
            for j in range(n):
                for sgn in (1.0, -1.0):
                    trial = q.copy()
                    trial[j] = np.clip(trial[j] + sgn * step, lo[j], hi[j])
                    vt = _alpha(pm, pd, trial)
                    if vt > v:
                        q, v, improved = trial, vt, True
            if not improved:
                step *= 0.5
        best = max(best, v)
    return best


def test_pendulum_bound_is_the_closed_form() -> None:
    """One link: g = m g0 (l/2) sin q, so α = m g0 l / 2 = 10 x 9.81 x 1 = 98.1 N m/rad."""
    bound = gravity_gradient_bound(RobotModel.from_robot("pendulum"))
    assert bound == pytest.approx(98.1, rel=1e-12)


@pytest.mark.parametrize(("robot", "per_joint", "n_random", "factor"), [
    ("planar_2r", 73, 0, 1.0),   # 5 deg grid on the torus; exact (18.2248, issue 11)
    ("planar_3r", 25, 0, 1.0),   # 15 deg grid on the 3-torus; exact
    # prismatic joint: the triangle inequality adds the full travel and the CoM lever along the same axis
    # (1.5 + 0.2 m instead of the reachable 1.3 m): measured factor 1.64
    ("rp_planar", 61, 0, 1.7),
    # spatial arm: entry bounds |g0| |p_i - o_d| are not reached together; measured factor 1.46
    ("iiwa7", 0, 1500, 1.5),
])
def test_bound_is_certified_and_tight(robot: str, per_joint: int, n_random: int, factor: float) -> None:
    bound = gravity_gradient_bound(RobotModel.from_robot(robot))
    found = global_search(robot, per_joint, n_random)
    assert bound >= found * (1 - SEARCH_TOL), f"{robot}: bound {bound} below a configuration's {found}"
    assert bound <= found * factor * (1 + SEARCH_TOL), f"{robot}: bound {bound} vs search {found}"


def test_scara_gravity_does_not_depend_on_q() -> None:
    """scara (003 Problem 7.3): gravity loads the vertical quill only and is constant, so α = 0; the bound sees it
    (every revolute axis is world-vertical, parallel to gravity)."""
    assert gravity_gradient_bound(RobotModel.from_robot("scara")) == 0.0
    assert global_search("scara", 0, 200, starts=1) <= 1e-12
