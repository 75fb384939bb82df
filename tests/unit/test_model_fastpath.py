"""RobotModel's cheap per-call path: results own their memory, arguments are checked as before.

The wrapper hands Pinocchio's freshly allocated results back without copying them again (see the note
above ``_mat`` in rc2_control/model.py). These tests prove that no result is a view into Pinocchio's
``Data`` (or into a cache of the wrapper) that a later call would overwrite, that a result may be
modified by the caller, that arguments are neither modified nor returned, and that the one-sum
finiteness test rejects every non-finite entry while accepting huge finite ones.

References:
    002_115a9099085e86c9.txt eq. (31) (the dynamic model whose terms are returned) and section 13.2.2
    (real-time computation: the model is evaluated at every 1 kHz control step).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import pinocchio as pin
import pytest

from rc2_control.model import RobotModel

# Robots covering every code path: 2 and 7 DOF (the benchmarked ones), 1 DOF (Pinocchio returns 1-D arrays
# for the Jacobian and the regressor, reshaped by the wrapper), continuous joints (q mapped to (cos, sin)).
ROBOTS = ("planar_2r", "iiwa7", "pendulum", "diffdrive")
SEED = 20261214


def _calls(model: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, Callable[[], object]]:
    """Every array-returning method of RobotModel at one state (frame=None and a named frame)."""
    other = model.frame_names[-1]
    return {
        "inertia": lambda: model.inertia(q),
        "coriolis": lambda: model.coriolis(q, qd),
        "inertia_dot": lambda: model.inertia_dot(q, qd),
        "gravity": lambda: model.gravity(q),
        "nle": lambda: model.nle(q, qd),
        "inverse_dynamics": lambda: model.inverse_dynamics(q, qd, qdd),
        "forward_dynamics": lambda: model.forward_dynamics(q, qd, qdd),
        "momentum": lambda: model.momentum(q, qd),
        "fk": lambda: model.fk(q),
        "fk_other": lambda: model.fk(q, other),
        "jacobian": lambda: model.jacobian(q),
        "jacobian_other": lambda: model.jacobian(q, other),
        "jacobian_dot_qd": lambda: model.jacobian_dot_qd(q, qd),
        "regressor": lambda: model.regressor(q, qd, qdd),
    }


# Results that do not depend on the state (still must not be shared between calls).
STATE_FREE: dict[str, Callable[[RobotModel], object]] = {
    "parameters": lambda m: m.parameters(),
    "link_masses": lambda m: m.link_masses(),
    "gravity_vector": lambda m: m.gravity_vector,
}


def _two_states(model: RobotModel) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(SEED)
    a = tuple(rng.uniform(-1.0, 1.0, model.nv) for _ in range(3))
    b = tuple(rng.uniform(-1.0, 1.0, model.nv) + 0.5 for _ in range(3))
    return a, b


# Results that are the same at every state for a robot, so that states A and B cannot tell them apart:
# the pendulum's M is a constant 1x1 and its C = 0 (002 eq. (36) with one coordinate); the diffdrive wheels
# spin about horizontal axes through their centres of mass (no gravity torque, constant M, C = 0) and its
# end-effector frame and the listed wheel frame keep their origins when the wheels turn. For the benchmarked
# planar_2r and iiwa7 every result depends on the state.
CONSTANT_RESULTS = {
    "planar_2r": set(),
    "iiwa7": set(),
    "pendulum": {"inertia", "coriolis", "inertia_dot"},
    "diffdrive": {"inertia", "coriolis", "inertia_dot", "gravity", "nle", "fk", "jacobian", "jacobian_other",
                  "jacobian_dot_qd"},
}


@pytest.mark.parametrize("robot", ROBOTS)
def test_results_are_not_aliased_across_calls(robot: str) -> None:
    """A result keeps its value after every other method was called at another state.

    If any method returned a view into Pinocchio's Data (data.M, data.tau, data.oMf[i], data.J ...), the
    calls at state B would overwrite the saved result of state A. Comparison is bit-exact: the same
    deterministic computation on the same inputs gives identical doubles.
    """
    model = RobotModel.from_robot(robot)
    (qa, qda, qdda), (qb, qdb, qddb) = _two_states(model)
    calls_a = _calls(model, qa, qda, qdda)
    saved = {name: call() for name, call in calls_a.items()}
    saved.update({name: get(model) for name, get in STATE_FREE.items()})
    expected = {name: np.array(value, copy=True) for name, value in saved.items()}
    at_b = {name: np.array(call(), copy=True) for name, call in _calls(model, qb, qdb, qddb).items()}
    for get in STATE_FREE.values():
        get(model)
    for name, value in saved.items():
        assert isinstance(value, np.ndarray) and value.dtype == np.float64, f"{robot} {name}: {type(value)}"
        assert np.array_equal(value, expected[name]), f"{robot} {name}: result changed by later calls (aliased)"
    # The check above can only fail if the state-B results differ from the state-A ones.
    constant = {name for name, value in at_b.items() if np.array_equal(value, expected[name])}
    assert constant == CONSTANT_RESULTS[robot], f"{robot}: results equal at states A and B: {sorted(constant)}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_results_may_be_modified_by_the_caller(robot: str) -> None:
    """Writing into a returned array changes neither the model nor the next result (no shared cache)."""
    model = RobotModel.from_robot(robot)
    (q, qd, qdd), _ = _two_states(model)
    getters: dict[str, Callable[[], object]] = dict(_calls(model, q, qd, qdd))
    getters.update({name: partial(get, model) for name, get in STATE_FREE.items()})
    for name, call in getters.items():
        first = call()
        assert isinstance(first, np.ndarray)
        expected = first.copy()
        first[...] = 1.0e6
        again = call()
        assert isinstance(again, np.ndarray)
        assert np.array_equal(again, expected), f"{robot} {name}: writing into a result changed the next one"


def test_arguments_are_neither_modified_nor_returned() -> None:
    """The wrapper passes float arrays through without a copy; it must not write into them or hand them back."""
    model = RobotModel.from_robot("iiwa7")
    (q, qd, qdd), _ = _two_states(model)
    args = (q.copy(), qd.copy(), qdd.copy())
    for name, call in _calls(model, q, qd, qdd).items():
        result = call()
        assert isinstance(result, np.ndarray)
        for arg in (q, qd, qdd):
            assert not np.shares_memory(result, arg), f"{name}: result shares memory with an argument"
    for arg, before in zip((q, qd, qdd), args, strict=True):
        assert np.array_equal(arg, before), "an argument was modified"


def test_any_array_like_gives_the_float_result() -> None:
    """Lists, tuples, int and float32 arrays are converted; the result equals the float64 one (bit-exact for
    values that float32 and int represent exactly)."""
    model = RobotModel.from_robot("planar_2r")
    q = np.array([0.5, -0.25])
    expected = model.inverse_dynamics(q, q, q)
    for conv in (list, tuple, lambda x: x.astype(np.float32), lambda x: x[::-1].copy()[::-1]):
        assert np.array_equal(model.inverse_dynamics(conv(q), conv(q), conv(q)), expected), conv
    strided = np.stack([q, q], axis=1)[:, 0]  # a non-contiguous view
    assert np.array_equal(model.inverse_dynamics(strided, strided, strided), expected)
    assert np.array_equal(model.gravity([1, 0]), model.gravity([1.0, 0.0]))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("position", [0, 1])
def test_every_non_finite_entry_is_rejected_with_its_argument_name(bad: float, position: int) -> None:
    model = RobotModel.from_robot("planar_2r")
    ok = np.array([0.1, 0.2])
    broken = ok.copy()
    broken[position] = bad
    with pytest.raises(ValueError, match="q: not finite"):
        model.gravity(broken)
    with pytest.raises(ValueError, match="qd: not finite"):
        model.inverse_dynamics(ok, broken, ok)
    with pytest.raises(ValueError, match="qdd: not finite"):
        model.inverse_dynamics(ok, ok, broken)
    with pytest.raises(ValueError, match="tau: not finite"):
        model.forward_dynamics(ok, ok, broken)
    with pytest.raises(ValueError, match="qd: not finite"):
        model.jacobian_dot_qd(ok, broken)


def test_opposite_infinities_and_overflowing_finite_values() -> None:
    """+inf and -inf together (their sum is nan) are rejected; finite entries whose sum overflows are accepted."""
    model = RobotModel.from_robot("planar_2r")
    with pytest.raises(ValueError, match="q: not finite"):
        model.gravity([np.inf, -np.inf])
    huge = np.array([1.0e308, 1.0e308])  # finite, but their sum is inf: the per-entry test must accept them
    assert np.all(np.isfinite(model.gravity(huge)))


def test_cached_frame_ids_match_pinocchio() -> None:
    """frame_id(name) is Pinocchio's getFrameId(name) for every frame of every robot tested here."""
    for robot in ROBOTS:
        model = RobotModel.from_robot(robot)
        pmodel = pin.buildModelFromUrdf(str(model.urdf_path))
        for name in model.frame_names:
            assert model.frame_id(name) == pmodel.getFrameId(name), f"{robot} {name}"
        assert model.frame_id() == pmodel.getFrameId(model.ee_frame)
