"""Derived Cartesian gains and the sampled-stability check at and near a kinematic singularity.

The outstretched planar 2R arm (q = 0) is the robot's zero pose and a common first state. There the
task inertia Λ = (J M⁻¹ Jᵀ)⁻¹ is unbounded along the radius, and a J-transpose law has a joint
direction with neither stiffness nor damping (a Jordan block at 1 in the sampled loop). Before
rc2_control.gains bounded Λ and set those free directions aside, the derived radial stiffness was
4e11 N/m and the verdict on the Jordan block depended on rounding (sqrt(eps) ~ 1e-8 against the
1e-9 margin), so a controller started at q = 0 was refused now and then.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import gains as G
from rc2_control.model import RobotModel

DT = 1e-3
EXACT = 1e-10  # relative: away from singularities Λ is the plain inverse, up to rounding
SINGULAR = np.zeros(2)
REGULAR = np.array([0.3, 1.2])


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def _mobility(model: RobotModel, q: np.ndarray, rows: list[int]) -> np.ndarray:
    J = model.jacobian(q)[rows]
    return J @ np.linalg.solve(model.inertia(q), J.T)


def test_task_inertia_is_the_plain_inverse_away_from_singularities(arm: RobotModel) -> None:
    rows = G._task_rows("cartesian_pd", arm, G.LAWS["cartesian_pd"].Gains())
    lam = G.task_inertia(arm, REGULAR, rows)
    np.testing.assert_allclose(lam, np.linalg.inv(_mobility(arm, REGULAR, rows)), rtol=EXACT)


def test_derived_cartesian_stiffness_is_bounded_at_the_outstretched_arm(arm: RobotModel) -> None:
    rows = G._task_rows("cartesian_pd_variant", arm, G.LAWS["cartesian_pd_variant"].Gains())
    A = _mobility(arm, SINGULAR, rows)
    g = G.derive_gains("cartesian_pd_variant", arm, SINGULAR, DT)
    w = G.default_bandwidth(DT)
    # Λ_ii ≤ 1 / (rcond λ_max(A)) for the translational rows alone (this task has no rotational row)
    bound = w * w / (G.TASK_INERTIA_RCOND * np.max(np.linalg.eigvalsh(A)))
    assert np.all(np.isfinite(g.kp)) and np.all(np.asarray(g.kp) <= bound * (1 + 1e-12))


@pytest.mark.parametrize("law", ["cartesian_pd", "cartesian_pd_variant", "pose_pd"])
@pytest.mark.parametrize("mass_scale", [1.0, 100.0])
def test_derived_gains_at_the_singularity_are_accepted_every_time(arm: RobotModel, law: str,
                                                                 mass_scale: float) -> None:
    model = arm.with_mass_scale(mass_scale) if mass_scale != 1.0 else arm
    g = G.derive_gains(law, model, SINGULAR, DT)
    for _ in range(20):  # the verdict must not depend on rounding
        check = G.refuse_unstable_gains(law, model, g, SINGULAR, DT)
        assert check.decidable and check.stable and check.spectral_radius <= G.MAX_SPECTRAL_RADIUS


def test_the_free_direction_is_named_and_does_not_hide_an_unstable_mode(arm: RobotModel) -> None:
    g = G.derive_gains("cartesian_pd_variant", arm, SINGULAR, DT)
    assert "1 free joint direction" in G.sampled_stability("cartesian_pd_variant", arm, g, SINGULAR, DT).message
    # a joint with no gains next to one with a divergent gain: the divergent mode is still found
    pd = G.LAWS["pd"].Gains(kp=(1e9, 0.0), kd=(0.0, 0.0))
    check = G.sampled_stability("pd", arm, pd, REGULAR, DT)
    assert check.decidable and not check.stable
    # with every direction acted on, the reduction changes nothing: same radius as the full 2n x 2n matrix
    pd = G.LAWS["pd"].Gains(kp=(300.0, 80.0), kd=(30.0, 5.0))
    Minv = np.linalg.inv(arm.inertia(REGULAR))
    full = G.transition_matrix(-Minv @ np.diag(pd.kp), -Minv @ np.diag(pd.kd), DT)
    rho = float(np.max(np.abs(np.linalg.eigvals(full))))
    assert G.sampled_stability("pd", arm, pd, REGULAR, DT).spectral_radius == pytest.approx(rho, rel=1e-12)


def test_no_gains_at_all_is_marginal_not_unstable(arm: RobotModel) -> None:
    check = G.sampled_stability("pd", arm, G.LAWS["pd"].Gains(kp=(0.0,), kd=(0.0,)), REGULAR, DT)
    assert check.decidable and check.stable and check.spectral_radius == 1.0
