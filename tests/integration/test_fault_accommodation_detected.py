"""Bag-backed test of config/scenarios/planar_3r_fault_accommodation_detected.yaml: the collision detector,
on the commanded torque, isolates the total actuator fault of joint3 at run time; the controller
(``accommodation_source: detector``) reconfigures torque_fault_tolerant from the next step (002 §20) and the
tip keeps its circle, which torque_lq without the reconfiguration loses.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import RobotModel
from rc2_control.trajectory import circle_reference

pytestmark = pytest.mark.integration

SCENARIO = "planar_3r_fault_accommodation_detected"
CENTER, RADIUS, PERIOD = np.array([0.15899461, 0.0, 1.06114388]), 0.2, 2.0  # the scenario's circle
FAULT_S = 0.5
DT = 1e-3  # [s] simulator period
RUN_S = 1.5  # [sim s]: the fault, its isolation and 1 s of the reconfigured task
# r_3 -> -u_cmd,3 with time constant 1/K_I = 10 ms; |u_cmd,3| is about 1.2 N m at the fault, so r_3 crosses the
# 1 N m threshold after -ln(1 - 1/1.2) / K_I ~ 18 ms (measured: 18 ms)
DETECT_WITHIN_S = 0.03
SETTLE_S = 0.3  # the wrong torque of the steps before the isolation decays with K_d = 20 (~6 time constants)
# Tip error from t_iso + SETTLE_S: the torque-level law is exact through the floating joint, what is left is the
# error built during the ~18 ms in which torque_lq still counted on the failed actuator, removed by the task PD
# (measured 3.3e-3 m at t_iso + 0.3 s, 1.7e-3 m at 1.5 s); without the reconfiguration the arm is lost (1.44 m).
TRACK_TOL = 5e-3  # [m]
LAG_FACTOR = 100.0


def _tip_error(res, model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    js = res.bag.joint_states()
    err = np.zeros(js.t.size)
    x, xd, xdd = np.zeros(3), np.zeros(3), np.zeros(3)
    for k, (t, q) in enumerate(zip(js.t, js.position)):
        circle_reference(float(t), CENTER, RADIUS, PERIOD, "xz", x, xd, xdd)
        err[k] = np.linalg.norm(model.fk(q)[:3, 3] - x)
    return js.t, err


def _controller_diag(bag, key: str) -> list[str]:
    out = []
    for _ns, arr in bag.messages("/diagnostics"):
        for st in arr.status:
            if st.name.endswith("controller"):
                out += [kv.value for kv in st.values if kv.key == key and kv.value]
    return out


def test_detector_isolation_drives_the_accommodation(run_scenario) -> None:
    model = RobotModel.from_robot("planar_3r")
    res = run_scenario(SCENARIO, duration=RUN_S)
    assert res.returncode == 0, res.stdout
    bag = res.bag
    # the detector's isolation: joint3, once, a few steps after the fault, at the state where r_3 crosses
    iso = [m for _ns, m in bag.messages("/collision/isolated_joint") if list(m.name)]
    assert [list(m.name) for m in iso] == [["joint3"]]
    t_iso = iso[0].header.stamp.sec + 1e-9 * iso[0].header.stamp.nanosec
    assert FAULT_S < t_iso <= FAULT_S + DETECT_WITHIN_S, t_iso
    r = bag.joint_states("/collision/residual")
    crossed = r.t[np.abs(r.effort[:, 2]) > 1.0]
    assert crossed.size and crossed[0] == pytest.approx(t_iso, abs=1e-9)
    assert np.abs(r.effort[r.t <= t_iso, :2]).max() < 1.0  # joints 1 and 2 stay below the threshold
    # the controller reconfigures from the next step: its /diagnostics name the joint and the state it answered
    # first with the reconfigured law, t_iso + one period
    acc_t = {float(v) for v in _controller_diag(bag, "accommodation_time_s")}
    assert len(acc_t) == 1 and acc_t.pop() == pytest.approx(t_iso + DT, abs=1e-6)
    assert set(_controller_diag(bag, "accommodated_joint")) == {"joint3"}
    # the task goes on with joint1 and joint2; joint3 floats
    t, err = _tip_error(res, model)
    js = bag.joint_states()
    after = t > t_iso + SETTLE_S
    assert t[-1] > RUN_S - 0.05
    assert np.ptp(js.position[after, 2]) > 0.05  # joint3 moves with the dynamics
    # the circle starts at 2 pi r / T = 0.63 m/s from rest: a critically damped error (omega = 10 rad/s) peaks at
    # v0 / (omega e) = 2.3e-2 m
    assert err[t < FAULT_S].max() < 3e-2
    assert err[after].max() < TRACK_TOL, err[after].max()
    print(f"t_iso = {t_iso:.3f} s; tip error after {t_iso + SETTLE_S:.3f} s: {err[after].max():.3g} m")
    # the same run without the reconfiguration: torque_lq throughout (the detector still isolates)
    plain = run_scenario(SCENARIO, duration=RUN_S, overrides={"controller.accommodation_source": "time"})
    assert plain.returncode == 0, plain.stdout
    t_p, err_p = _tip_error(plain, model)
    print(f"without accommodation: {err_p[t_p > t_iso + SETTLE_S].max():.3g} m")
    assert err_p[t_p > t_iso + SETTLE_S].max() > LAG_FACTOR * err[after].max()
