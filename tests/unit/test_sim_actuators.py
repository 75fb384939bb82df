"""The DC-motor actuator of the simulator (rc2_sim.actuators, 003 ch. 5: current loop, torque constant,
saturation) against the first-order closed form, alone and inside the pure simulator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_core.robots import load_robot_spec
from rc2_sim.actuators import DcMotor
from rc2_sim.physics import Simulation

DT = 1e-3
T_I = 0.005  # [s] current-loop time constant
KT = 2.0  # [N m/A]
EXACT = 1e-12  # the exact discretisation of a linear ODE: only rounding separates it from the closed form


def _closed_form_current(i_r: float, t: np.ndarray) -> np.ndarray:
    return i_r * (1.0 - np.exp(-t / T_I))


def _closed_form_mean_torque(i_r: float, k: np.ndarray) -> np.ndarray:
    """k_t/dt ∫_{k dt}^{(k+1) dt} i_r (1 − e^{−t/T}) dt."""
    a, b = k * DT, (k + 1) * DT
    return KT * i_r * (1.0 - T_I / DT * (np.exp(-a / T_I) - np.exp(-b / T_I)))


def test_step_response_is_the_first_order_closed_form() -> None:
    motor = DcMotor(2, (T_I,), (KT,), (math.inf,))
    tau_c = np.array([3.0, -1.0])
    steps = 40
    taus, currents = np.zeros((steps, 2)), np.zeros((steps, 2))
    for k in range(steps):
        taus[k], sat = motor.step(tau_c, DT)
        currents[k] = motor.current
        assert not sat.any()
    t = (np.arange(steps) + 1) * DT
    for j in range(2):
        i_r = tau_c[j] / KT
        assert np.abs(currents[:, j] - _closed_form_current(i_r, t)).max() < EXACT
        assert np.abs(taus[:, j] - _closed_form_mean_torque(i_r, np.arange(steps))).max() < EXACT
    # one time constant: 63.2 % of the command (1 − 1/e)
    assert KT * currents[round(T_I / DT) - 1, 0] == pytest.approx(tau_c[0] * (1 - math.exp(-1)), rel=1e-12)


def test_current_limit_saturates_the_reference() -> None:
    motor = DcMotor(1, (T_I,), (KT,), (1.5,))
    for _ in range(200):  # 40 time constants: the lag has died out (e^-40)
        tau, sat = motor.step(np.array([10.0]), DT)
        assert sat[0]
    assert tau[0] == pytest.approx(KT * 1.5, rel=1e-12)
    assert motor.torque_limit[0] == pytest.approx(3.0)
    tau, sat = motor.step(np.array([1.0]), DT)  # inside the limit again: the current decays towards 0.5 A
    assert not sat[0]
    assert 1.0 < tau[0] < 3.0


@pytest.mark.parametrize("kwargs, match", [
    ({"time_constant_s": (0.0,)}, "time_constant_s must be > 0"),
    ({"torque_constant": (1.0, 2.0, 3.0)}, "expected 1 or 2 values"),
    ({"current_limit": (-1.0,)}, "current_limit must be > 0"),
])
def test_bad_parameters_are_refused(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        DcMotor(2, **kwargs)


def test_simulation_applies_the_lagged_torque_and_reset_clears_the_current() -> None:
    urdf = load_robot_spec("planar_2r").urdf_path
    cmd = np.array([5.0, 0.0])
    with Simulation(urdf, dt=DT, gravity=(0.0, 0.0, 0.0), actuator=DcMotor(2, (T_I,), (KT,))) as lagged, \
            Simulation(urdf, dt=DT, gravity=(0.0, 0.0, 0.0)) as ideal:
        efforts = []
        for _ in range(10):
            efforts.append(lagged.step(cmd).effort[0])
            assert ideal.step(cmd).effort[0] == 5.0
        i_r = cmd[0] / KT
        assert np.abs(np.array(efforts) - _closed_form_mean_torque(i_r, np.arange(10))).max() < EXACT
        # the lag costs motion: after 10 ms the lagged arm has moved less (by about T_i/t of the ideal, > 30 %)
        assert 0 < lagged.q[0] < 0.7 * ideal.q[0]
        lagged.reset()
        assert np.all(lagged.actuator.current == 0.0)  # type: ignore[union-attr]
        assert lagged.step(cmd).effort[0] == pytest.approx(_closed_form_mean_torque(i_r, np.array([0]))[0])


def test_simulation_refuses_an_actuator_of_the_wrong_size() -> None:
    with pytest.raises(ValueError, match="actuator: built for 3 joints"):
        Simulation(load_robot_spec("planar_2r").urdf_path, actuator=DcMotor(3))


def test_sim_node_actuator_parameters_are_validated() -> None:
    """``actuator.*`` of the sim node: per-joint lists of 1 or n values (checked before launch), positive
    values (checked by the parameter declaration), ideal = no actuator."""
    from rc2_core.params import from_flat
    from rc2_sim.nodes.sim_node import ActuatorParams, build_actuator, validate_parameters

    joints = ["joint1", "joint2"]
    validate_parameters({"actuator.time_constant_s": [0.01, 0.02]}, joints)
    with pytest.raises(ValueError, match=r"'actuator\.torque_constant' has 3 values"):
        validate_parameters({"actuator.torque_constant": [1.0, 2.0, 3.0]}, joints)
    assert build_actuator(ActuatorParams(), 2) is None
    ap = from_flat(ActuatorParams, {"actuator.model": "dc_motor", "actuator.time_constant_s": [0.01, 0.02],
                                    "actuator.current_limit": [3.0]}, "actuator.")
    motor = build_actuator(ap, 2)
    assert motor is not None and np.allclose(motor.T, [0.01, 0.02]) and np.allclose(motor.i_max, [3.0, 3.0])
    with pytest.raises(ValueError):
        from_flat(ActuatorParams, {"actuator.time_constant_s": [0.0]}, "actuator.")
    with pytest.raises(ValueError):
        from_flat(ActuatorParams, {"actuator.model": "hydraulic"}, "actuator.")


def test_sim_node_elastic_parameters() -> None:
    """``elastic.*``: no stiffness = rigid joints; per-joint lists of 1 or n values."""
    from rc2_core.params import from_flat
    from rc2_sim.nodes.sim_node import ElasticParams, build_elastic, validate_parameters

    assert build_elastic(ElasticParams(), 2) is None
    el = build_elastic(from_flat(ElasticParams, {"elastic.stiffness": [400.0], "elastic.motor_inertia": [0.5, 0.2]},
                                 "elastic."), 2)
    assert el is not None and np.allclose(el.K, [400.0, 400.0]) and np.allclose(el.B, [0.5, 0.2])
    with pytest.raises(ValueError, match=r"'elastic\.stiffness' has 3 values"):
        validate_parameters({"elastic.stiffness": [1.0, 2.0, 3.0]}, ["joint1", "joint2"])
    with pytest.raises(ValueError):
        from_flat(ElasticParams, {"elastic.motor_inertia": [0.0]}, "elastic.")
