"""RobotModel.unchecked: the control-loop fast path gives the checked methods' results, in fresh arrays.

Oracle: the checked :class:`RobotModel` methods (themselves tested against closed forms and identities in
test_model.py) on random states of every robot kind (2 and 7 DOF, 1 DOF with reshaped results, continuous
joints mapped to (cos, sin)).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import RobotModel

ROBOTS = ("planar_2r", "iiwa7", "pendulum", "diffdrive")
EXACT = 1e-12  # the same Pinocchio calls on the same inputs: bit-identical up to nothing but order of operations
SEED = 20261215
OPERATIONS = ("inertia", "coriolis", "gravity", "nle", "inverse_dynamics", "forward_dynamics", "regressor",
              "momentum", "fk", "jacobian", "jacobian_dot_qd")
ARGS = {"inertia": 1, "gravity": 1, "fk": 1, "jacobian": 1, "coriolis": 2, "nle": 2, "momentum": 2,
        "jacobian_dot_qd": 2, "inverse_dynamics": 3, "forward_dynamics": 3, "regressor": 3}


@pytest.mark.parametrize("robot", ROBOTS)
def test_unchecked_equals_checked(robot: str) -> None:
    model = RobotModel.from_robot(robot)
    fast = model.unchecked
    rng = np.random.default_rng(SEED)
    for _ in range(5):
        state = [rng.uniform(-1.0, 1.0, model.nv) for _ in range(3)]
        for op in OPERATIONS:
            args = state[:ARGS[op]]
            expected = getattr(model, op)(*args)
            got = getattr(fast, op)(*args)
            assert got.shape == expected.shape, op
            np.testing.assert_allclose(got, expected, atol=EXACT, err_msg=f"{robot}.{op}")
    other = model.frame_names[-1]
    q = state[0]
    np.testing.assert_allclose(fast.fk(q, model.frame_id(other)), model.fk(q, other), atol=EXACT)
    np.testing.assert_allclose(fast.jacobian(q, model.frame_id(other)), model.jacobian(q, other), atol=EXACT)


@pytest.mark.parametrize("robot", ("planar_2r", "iiwa7"))
def test_unchecked_results_are_not_aliased(robot: str) -> None:
    """A result must survive the next call (no view into Pinocchio's Data)."""
    model = RobotModel.from_robot(robot)
    fast = model.unchecked
    rng = np.random.default_rng(SEED)
    s1 = [rng.uniform(-1.0, 1.0, model.nv) for _ in range(3)]
    s2 = [rng.uniform(-1.0, 1.0, model.nv) for _ in range(3)]
    for op in OPERATIONS:
        first = getattr(fast, op)(*s1[:ARGS[op]])
        keep = first.copy()
        getattr(fast, op)(*s2[:ARGS[op]])
        np.testing.assert_array_equal(first, keep, err_msg=op)
