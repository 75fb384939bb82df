"""Bag-backed collision and fault scenarios of issue 6 (sim + controller + collision_detector, lockstep).

Each test runs a scenario of config/scenarios through ``rc2 launch`` and checks the recorded bag
against quantities recomputed from the recorded states with the pure model (002 §20).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

# The simulator reproduces Pinocchio to ~1e-9 per step (issue 2), and the residual's discretisation is
# exact for its integrator: with the exact model a collision-free residual stays at round-off
# (~1e-12 N m in `rc2 bench collision`); 1e-6 N m leaves room for float64 round-trips through the bag.
NOISE_TOL = 1e-6  # [N m or N]
# Residual vs the first-order filter of tau_ext = J^T F recomputed from the recorded states: same
# equations, errors accumulate over ~1000 samples of 1e-9 model mismatch.
TAU_EXT_TOL = 1e-3  # [N m]
# Identified force vs the applied one after 100 ms of contact: the residual lags J^T F by its 10 ms
# time constant while the arm moves along the trajectory (J changes by ~1 % in 10 ms).
FORCE_REL_TOL = 0.03
THRESHOLD = 1.0  # [N m] the scenarios' detection threshold
GAIN = 100.0  # [1/s] the scenarios' residual gain
DT = 1e-3  # [s] simulator period
# The controller hears /collision/detected asynchronously (it is not a lockstep participant): in
# lockstep the sim advances one step per controller answer, so a few ms of wall latency are a few sim
# steps; 0.1 s of sim time bounds it on a loaded machine.
REACTION_LATENCY_S = 0.1
# The detector is a lockstep participant (sim `lockstep_peers: [/collision/residual]`): the sim steps
# only once the residual of the current state has been published, so the detector can never trail the
# loop or drop a sample. When the run is stopped (SIGINT to every node at once) only the very last state
# may go out without its residual: one sample, two for safety.
END_SLACK_SAMPLES = 2
START_SLACK_S = 0.2  # [s] of sim time before the recorder has matched /collision/residual


def residual_arrays(bag, topic: str = "/collision/residual"):
    """(t (N,), r (N, n)) from /collision/residual (JointState, effort = r), one row per step.

    A residual the detector sent again for a repeated state (the simulator asking again) is the same
    sample and counts once.
    """
    res = bag.joint_states(topic)
    return res.t, res.effort


def diag_values(bag, key: str) -> list[str]:
    out = []
    for _ns, arr in bag.messages("/diagnostics"):
        for st in arr.status:
            if st.name.endswith("collision_detector"):
                out += [kv.value for kv in st.values if kv.key == key]
    return out


def first_exceed(t, r, threshold=THRESHOLD):
    above = np.any(np.abs(r) > threshold, axis=1)
    return float(t[np.argmax(above)]) if above.any() else None


def filtered(tau_ext: np.ndarray) -> np.ndarray:
    """The residual's ideal response: r_{k+1} = r_k + (1 - exp(-K_I dt)) (tau_ext_k - r_k) (002 eq. (179))."""
    a = 1 - np.exp(-GAIN * DT)
    out = np.zeros_like(tau_ext)
    for k in range(len(tau_ext) - 1):
        out[k + 1] = out[k] + a * (tau_ext[k] - out[k])
    return out


class Aligned:
    """The joint states whose residual is in the bag: t, position, velocity, effort rows aligned with r."""

    def __init__(self, js, i0: int, n: int) -> None:
        self.t = js.t[i0:i0 + n]
        self.position = js.position[i0:i0 + n]
        self.velocity = js.velocity[i0:i0 + n]
        self.effort = js.effort[i0:i0 + n]


def check_no_dropped_residual(bag, t_r) -> Aligned:
    """One residual per joint state with the same stamps and no sample missing inside the run.

    The recorder may join /collision/residual a little after the first states (the topic is
    transient-local, so this is a safety margin), so the recorded residuals may start up to
    START_SLACK_S late; at the end at most END_SLACK_SAMPLES may be missing (the detector is a
    lockstep participant); inside, they must be contiguous, and the detector itself must have seen no
    gap (its diagnostics).
    """
    js = bag.joint_states()
    assert len(t_r) > 0
    i0 = int(np.argmin(np.abs(js.t - t_r[0])))
    assert js.t[i0] == pytest.approx(t_r[0], abs=1e-9) and t_r[0] <= START_SLACK_S
    assert len(js.t) - (i0 + len(t_r)) <= END_SLACK_SAMPLES, \
        f"{len(t_r)} residual samples for {len(js.t)} joint states"
    np.testing.assert_allclose(t_r, js.t[i0:i0 + len(t_r)], atol=1e-9)  # contiguous, same stamps
    gaps = diag_values(bag, "gaps")
    assert gaps and set(gaps) == {"0"}, f"the detector saw gaps: {set(gaps)}"
    return Aligned(js, i0, len(t_r))


def test_rp_collision_tip_normal(run_scenario) -> None:
    """20 N normal to link 2 at the tip, 2-3 s: r = (q2 * 20, 0) filtered; detected after 2 s only."""
    res = run_scenario("rp_collision_tip_normal")
    assert res.returncode == 0, res.stdout
    t, r = residual_arrays(res.bag)
    js = check_no_dropped_residual(res.bag, t)
    model = RobotModel.from_robot("rp_planar")
    # tau_ext of interval k (force applied while 2 <= t_k < 3 at the state of the interval's start)
    tau_ext = np.zeros_like(r)
    for k, tk in enumerate(js.t):
        if 2.0 - 1e-9 <= tk < 3.0 - 1e-9:
            F = model.fk(js.position[k], "link2")[:3, :3] @ np.array([0.0, 0.0, 20.0])
            tau_ext[k] = model.jacobian(js.position[k], "tip")[:3].T @ F
    assert np.allclose(tau_ext[(js.t > 2.0) & (js.t < 2.99), 0], 20.0 * js.position[(js.t > 2.0) & (js.t < 2.99), 1],
                       atol=1e-9)  # closed form: normal force at distance q2
    expected = filtered(tau_ext)
    assert np.max(np.abs(r - expected)) < TAU_EXT_TOL
    # the prismatic joint feels nothing (up to the pybullet/Pinocchio agreement under an applied force)
    assert np.max(np.abs(r[:, 1])) < TAU_EXT_TOL
    assert np.max(np.abs(r[t < 2.0])) < NOISE_TOL  # nothing before the force
    assert np.max(np.abs(r[:, 0])) > 10.0  # ~ 20 N x 0.8-1 m: the residual does respond
    t_det = first_exceed(t, r)
    assert t_det is not None and 2.0 < t_det <= 2.0 + 0.005  # 1 N m of a ~16-20 N m step at K_I = 100: < 1 ms
    det_times = [float(v) for v in diag_values(res.bag, "detection_time_s") if v]
    assert det_times and min(det_times) == pytest.approx(t_det, abs=1e-6)
    links = {v for v in diag_values(res.bag, "isolated_link") if v}
    assert links == {"link1"}  # detected, but isolated to link 1 (002 §20.3.3): r_2 is zero
    # identification at the known contact point (the tip): F = pinv(J_tip^T) r, 20 N normal to link 2
    k_of = {round(tk * 1e9): k for k, tk in enumerate(js.t)}
    checked = 0
    for _ns, w in res.bag.messages("/collision/wrench"):
        tw = w.header.stamp.sec + 1e-9 * w.header.stamp.nanosec
        if not (2.1 <= tw < 3.0) or round(tw * 1e9) not in k_of:
            continue
        assert w.header.frame_id == "link1"
        k = k_of[round(tw * 1e9)]
        F = model.fk(js.position[k - 1], "link2")[:3, :3] @ np.array([0.0, 0.0, 20.0])
        F_hat = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
        assert np.linalg.norm(F_hat - F) < FORCE_REL_TOL * 20.0
        checked += 1
    assert checked > 10


def test_planar_3r_collision_obstacle(run_scenario) -> None:
    """A real pybullet contact with link 3: detected within 10 ms, isolated to link 3, float reaction."""
    res = run_scenario("planar_3r_collision_obstacle")
    assert res.returncode == 0, res.stdout
    t, r = residual_arrays(res.bag)
    js = check_no_dropped_residual(res.bag, t)
    gt = res.bag.messages("/ground_truth/external_wrench")
    contact = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.header.frame_id) for _ns, m in gt
               if np.linalg.norm([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]) > 0]
    assert contact, "the arm never touched the obstacle"
    t_contact, link_contact = contact[0]
    assert link_contact == "link3"
    assert np.max(np.abs(r[t < t_contact - DT])) < NOISE_TOL  # free motion before the contact
    det_times = [float(v) for v in diag_values(res.bag, "detection_time_s") if v]
    assert det_times, "no detection"
    t_det = min(det_times)
    # within 10 ms of the first contact (one extra sample: ground truth and residual stamp conventions)
    assert t_contact - DT <= t_det <= t_contact + 0.010 + DT
    assert {v for v in diag_values(res.bag, "isolated_link") if v} == {"link3"}
    wrenches = [m for _ns, m in res.bag.messages("/collision/wrench") if m.header.frame_id]
    assert wrenches and all(m.header.frame_id == "link3" for m in wrenches)
    # reaction "float": after the controller heard the detection, commands are exactly g(q)
    model = RobotModel.from_robot("planar_3r")
    state_by_ns = {round(tk * 1e9): k for k, tk in enumerate(js.t)}
    late = []
    for _ns, cmd in res.bag.messages("/joint_commands"):
        tc = cmd.header.stamp.sec + 1e-9 * cmd.header.stamp.nanosec
        k = state_by_ns.get(round(tc * 1e9))
        if k is None:
            continue
        err = np.max(np.abs(np.array(cmd.effort) - model.gravity(js.position[k])))
        if tc < t_contact - DT:
            assert err > 1e-6 or np.max(np.abs(js.velocity[k])) < 1e-3  # PD active while moving
        elif tc > t_det + REACTION_LATENCY_S:
            late.append(err)
    assert late, "no commands after the reaction"
    assert max(late) < 1e-9  # gravity compensation only (same model, float64)


def test_planar_2r_actuator_fault(run_scenario) -> None:
    """Bias fault of 5 N m on actuator 2 from 1.5 s: detected and isolated to joint 2, not joint 1."""
    res = run_scenario("planar_2r_actuator_fault")
    assert res.returncode == 0, res.stdout
    t, r = residual_arrays(res.bag)
    check_no_dropped_residual(res.bag, t)
    assert np.max(np.abs(r[t < 1.5])) < NOISE_TOL
    assert np.max(np.abs(r[:, 0])) < NOISE_TOL  # joint 1: nothing at all (decoupled residual)
    # r_2 -> u_applied - u_cmd = +5 N m with time constant 1/K_I = 10 ms: settled after 0.5 s
    assert t[-1] > 2.0
    assert r[-1, 1] == pytest.approx(5.0, abs=TAU_EXT_TOL)
    t_det = first_exceed(t, r)
    assert t_det is not None and 1.5 < t_det <= 1.5 + 0.005  # 1/5 of the step: ~2 ms at K_I = 100 1/s
    assert {v for v in diag_values(res.bag, "isolated_link") if v} == {"link2"}
    detected = [m.data for _ns, m in res.bag.messages("/collision/detected")]
    assert detected[-1] is True


def test_planar_3r_free_motion_no_false_alarm(run_scenario) -> None:
    """Fast collision-free motion: no detection at 1 N m; report the noise floor, exact and 5 % mass error.

    The suite runs 3 s of motion; the 60 s figures come from ``rc2 bench collision``.
    """
    res = run_scenario("planar_3r_free_motion")
    assert res.returncode == 0, res.stdout
    t, r = residual_arrays(res.bag)
    js = check_no_dropped_residual(res.bag, t)
    assert np.max(np.abs(js.velocity)) > 5.0  # fast: several rad/s
    floor_exact = np.max(np.abs(r), axis=0)
    assert np.all(floor_exact < NOISE_TOL)
    assert not any(m.data for _ns, m in res.bag.messages("/collision/detected"))
    # the same states through a residual that believes 5 % more mass (offline, pure layer)
    from rc2_control.residual import MomentumResidual

    wrong = MomentumResidual(RobotModel.from_robot("planar_3r").with_mass_scale(1.05), GAIN)
    r5 = np.array([wrong.step(js.position[0], js.velocity[0], np.zeros(3), DT)]
                  + [wrong.step(js.position[k], js.velocity[k], js.effort[k], js.t[k] - js.t[k - 1])
                     for k in range(1, len(js.t))])
    floor_5 = np.max(np.abs(r5), axis=0)
    print(f"residual noise floor [N m]: exact {floor_exact}, 5 % mass error {floor_5}")
    assert np.max(floor_5) > 100 * NOISE_TOL  # the model error is visible: thresholds must be calibrated
    # thresholds calibrated on a DIFFERENT collision-free motion (the benchmark's multi-sine, 10 s on the
    # pybullet core, same 5 % error) still give no detection on this run
    from rc2_bringup.benchmarks import collision as bench_collision
    from rc2_control.collision import calibrate_thresholds

    cal_run = bench_collision.simulate(RobotModel.from_robot("planar_3r"), 10.0)
    th = calibrate_thresholds(bench_collision.residuals(RobotModel.from_robot("planar_3r").with_mass_scale(1.05),
                                                        cal_run), factor=1.5, min_threshold=THRESHOLD)
    print(f"thresholds calibrated with a 5 % mass error [N m]: {th}")
    assert np.all(np.abs(r5) < th)
    # The scenario's second detector believes the 5 % mass error itself (model.mass_scale, remapped
    # topics, a lockstep participant too): its residual is the off-line one, sample by sample, and
    # with the thresholds of its YAML (calibrated by `rc2 bench collision`) it never detects.
    t_node5, r_node5 = residual_arrays(res.bag, "/collision_mass_error/residual")
    i0 = int(np.argmin(np.abs(js.t - t_node5[0])))
    assert js.t[i0] == pytest.approx(t_node5[0], abs=1e-9) and len(t_node5) >= len(js.t) - i0 - END_SLACK_SAMPLES
    SAME_CODE_TOL = 1e-9  # the node runs the same MomentumResidual on the same float64 states
    np.testing.assert_allclose(r_node5, r5[i0:i0 + len(r_node5)], atol=SAME_CODE_TOL)
    assert np.max(np.abs(r_node5)) > 100 * NOISE_TOL  # the model error is there ...
    assert not any(m.data for _ns, m in res.bag.messages("/collision_mass_error/detected"))  # ... and no alarm
