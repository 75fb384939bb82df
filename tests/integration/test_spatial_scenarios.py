"""Bag-backed tests of the spatial-arm scenarios (config/scenarios/iiwa7_*.yaml, scara_pick_and_place,
arm_pid_derived_gains).

Each scenario runs through ``rc2 launch`` (lockstep, 1 kHz); the recorded /joint_states are checked
against closed forms computed with rc2's model (the believed model is the true one in these
scenarios). The simulator integrates with semi-implicit Euler and holds each command one step,
which sets the tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import orientation as ori
from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1])


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("iiwa7")


def _run(run_scenario, name, overrides=None):  # type: ignore[no-untyped-def]
    res = run_scenario(name, overrides=overrides)
    assert res.returncode == 0, res.stdout
    assert "no /joint_commands for the state" not in res.stdout, res.stdout  # no lockstep timeout
    return res


def test_iiwa7_gravity_compensation_keeps_the_arm_still(run_scenario) -> None:  # type: ignore[no-untyped-def]
    js = _run(run_scenario, "iiwa7_gravity_compensation").bag.joint_states()
    assert js.t.size >= 1000
    HOLD = 1e-6  # exact model: the residual acceleration is round-off of g(q) (~1e-12 N m) over 1 s
    assert np.abs(js.position - Q0).max() < HOLD


def test_iiwa7_computed_torque_tracks_the_quintic(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = _run(run_scenario, "iiwa7_computed_torque")
    js, ref = res.bag.joint_states(), res.bag.joint_states("/controller/reference")
    index = {round(t * 1e9): i for i, t in enumerate(js.t)}
    pairs = [(k, index[round(t * 1e9)]) for k, t in enumerate(ref.t) if round(t * 1e9) in index]
    e = np.array([ref.position[k] - js.position[i] for k, i in pairs])
    assert len(pairs) > 1500
    # the arm starts on the trajectory: the error is what the 1 kHz sampling and the one-step command
    # hold leave (measured 6e-5 rad); 5e-4 is ~8x that and far below the 0.4 rad of motion
    TRACK = 5e-4
    assert np.abs(e).max() < TRACK
    goal = np.array([0.5, 0.3, 0.2, -1.6, -0.1, 1.1, 0.6])
    assert np.abs(js.position[-1] - goal).max() < 1e-4  # 0.5 s after the end: e^{-10}-decayed lag


def test_iiwa7_cartesian_pose_reaches_the_point_with_orientation_held(run_scenario, model) -> None:  # type: ignore[no-untyped-def]
    """pose_fl: on the exact model p̈ = a (002 eq. (121)): e(t) = e0 (1 + ωt) e^{-ωt}, ω = 20 rad/s (ė0 = 0)."""
    res = _run(run_scenario, "iiwa7_cartesian_pose")
    js = res.bag.joint_states()
    p_d = np.array([0.55, 0.15, 0.55])
    T0 = model.fk(Q0)
    e0 = p_d - T0[:3, 3]
    w = 20.0
    worst_lin, worst_ang = 0.0, 0.0
    for t, q in zip(js.t, js.position, strict=True):
        T = model.fk(q)
        predicted = e0 * (1 + w * t) * np.exp(-w * t)
        worst_lin = max(worst_lin, float(np.linalg.norm((p_d - T[:3, 3]) - predicted)))
        worst_ang = max(worst_ang, ori.axis_angle(T0[:3, :3] @ T[:3, :3].T)[1])
    # sampling + one-step hold shift the discrete poles by ~ω dt / 2 = 1 %: 2 % of |e0| leaves room
    assert worst_lin < 2e-2 * np.linalg.norm(e0)
    assert worst_ang < 1e-3  # the orientation is held (measured ~4e-5 rad during the transient) [rad]
    ee = [m.pose for _, m in res.bag.messages("/controller/ee_pose")][-1]
    assert np.allclose([ee.position.x, ee.position.y, ee.position.z], p_d, atol=1e-6)
    quat = np.array([ee.orientation.x, ee.orientation.y, ee.orientation.z, ee.orientation.w])
    assert ori.axis_angle(ori.matrix_from_quaternion(quat) @ T0[:3, :3].T)[1] < 1e-5


def test_iiwa7_collision_on_link_5_detected_isolated_identified(run_scenario, model) -> None:  # type: ignore[no-untyped-def]
    """iiwa7_collision: 18 N / 12 N on link 5 during [0.5, 1.0) s; r ~ J_cᵀ F (002 §20.3.3)."""
    from rc2_control.collision import isolate

    res = _run(run_scenario, "iiwa7_collision")
    msgs = res.bag.messages("/collision/residual")
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _ns, m in msgs])
    r = np.array([list(m.effort) for _ns, m in msgs])
    NOISE = 1e-6  # exact model: the collision-free residual is round-off (~1e-14 N m measured)
    THRESHOLD = 0.2  # the scenario's [N m]
    assert np.abs(r[t < 0.5]).max() < NOISE
    assert np.abs(r[:, 5:]).max() < NOISE  # joints 6, 7 are beyond the contact link: J_c has zero columns
    above = np.any(np.abs(r) > THRESHOLD, axis=1)
    assert 0.5 <= t[np.argmax(above)] <= 0.505  # K_I = 200 and a ~1.7 N m step on joint 4: a few samples
    # isolated to link 5 once r_5 has risen over its threshold (the first samples, and the decay after
    # the force, see joint 4 alone: r_5 is the smallest component)
    during = (t >= 0.505) & (t < 1.0)
    assert all(isolate(x, THRESHOLD) == 4 for x in r[during])
    js = res.bag.joint_states()
    k_of = {round(tk * 1e9): k for k, tk in enumerate(js.t)}
    IDENTIFY = 0.05  # the 5 % (measured 0.6 %: r lags J_cᵀ F by 5 ms while the arm yields)
    checked = 0
    for _ns, w in res.bag.messages("/collision/wrench"):
        tw = w.header.stamp.sec + 1e-9 * w.header.stamp.nanosec
        if not (0.55 <= tw < 1.0):
            continue
        assert w.header.frame_id == "lbr_iiwa_link_5"
        F = model.fk(js.position[k_of[round(tw * 1e9)]], "lbr_iiwa_link_5")[:3, :3] @ np.array([18.0, 0.0, 12.0])
        F_hat = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
        assert np.linalg.norm(F_hat - F) < IDENTIFY * np.linalg.norm(F)
        checked += 1
    assert checked > 20


def _pose_errors(model: RobotModel, js, T_d: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.array([np.linalg.norm(ori.pose_error(T_d, model.fk(q))) for q in js.position])


def test_iiwa7_null_space_posture_holds_the_pose_and_approaches_the_posture(run_scenario, model) -> None:  # type: ignore[no-untyped-def]
    js = _run(run_scenario, "iiwa7_null_space_posture").bag.joint_states()
    posture = np.array([0.7, 0.6, -0.8, -1.2, 0.7, 0.8, 0.1])
    err = _pose_errors(model, js, model.fk(Q0))
    # forward Euler of the self-motion (|q̇_0| <= ~2 rad/s) leaves O(dt |q̇_0|²)/K ~ 1e-4 of pose error
    POSE_HOLD = 2e-4  # [m + rad]
    assert err.max() < POSE_HOLD
    dist = np.linalg.norm(js.position - posture, axis=1)
    assert np.all(np.diff(dist) <= 1e-9)  # the posture distance never grows
    assert dist[-1] < dist[0] - 0.2  # and the self-motion did move the arm


def test_iiwa7_sns_bounds_the_joint_velocities_and_reaches_the_pose(run_scenario, model) -> None:  # type: ignore[no-untyped-def]
    res = _run(run_scenario, "iiwa7_sns")
    VMAX = 0.2  # the scenario's velocity_limit [rad/s]
    cmds = np.array([list(m.velocity) for _ns, m in res.bag.messages("/joint_commands")])
    assert np.abs(cmds).max() <= VMAX + 1e-9
    assert np.abs(cmds).max() > 0.99 * VMAX  # the bound is active
    js = res.bag.joint_states()
    T_d = model.fk(Q0)
    T_d[:3, 3] = [0.62, 0.06, 0.55]
    err = _pose_errors(model, js, T_d)
    assert err[-1] < 1e-4  # reached (later than the unbounded law would) [m + rad]


# --- scara_pick_and_place ------------------------------------------------------------------------------

#: via frames of config/scenarios/scara_pick_and_place.yaml: (time [s], position [m], yaw of the tool [rad])
_YAW0, _YAW1 = 1.2, 1.2 + np.pi / 2
PICK_AND_PLACE = [
    (1.0, (1.40, 1.10, 0.75), _YAW0),  # approach: above the pick point
    (1.5, (1.40, 1.10, 0.60), _YAW0),  # descend
    (1.8, (1.40, 1.10, 0.60), _YAW0),  # grasp dwell
    (2.3, (1.40, 1.10, 0.75), _YAW0),  # lift
    (3.5, (1.00, 1.60, 0.75), _YAW1),  # transfer, turning the tool 90 degrees
    (4.0, (1.00, 1.60, 0.60), _YAW1),  # descend
    (4.3, (1.00, 1.60, 0.60), _YAW1),  # release dwell
    (4.8, (1.00, 1.60, 0.75), _YAW1),  # retreat
]


def test_scara_pick_and_place_reaches_every_via_frame_on_time(run_scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """pose_clik follows the SE(3) segments: each via frame reached at its time, orientation included."""
    from rc2_bringup.spatial_plots import plot_pose_tracking, pose_tracking

    res = _run(run_scenario, "scara_pick_and_place")
    tr = pose_tracking(res.bag)
    assert tr.t.size >= 2400  # 500 Hz for 5 s
    # at rest at a via frame the CLIK error only carries the one-step command hold of the motion
    # just before it (which ends with zero velocity and acceleration; measured <= 9.4e-5 m and
    # 3.2e-4 rad): 1 mm and 1 mrad, far below the 0.15 m and 1.57 rad of the motions
    VIA_POS, VIA_ANG = 1e-3, 1e-3
    for t_via, p_via, yaw in PICK_AND_PLACE:
        k = int(np.argmin(np.abs(tr.t - t_via)))
        assert abs(tr.t[k] - t_via) < 1e-6
        R_via = ori.rot_z3(yaw) @ ori.rot_x3(np.pi)
        assert np.linalg.norm(tr.p[k] - p_via) < VIA_POS, (t_via, tr.p[k])
        assert ori.axis_angle(R_via @ tr.R[k].T)[1] < VIA_ANG, t_via
    # along the whole path: within 1 mm / 5 mrad of the reference (measured 1.5e-4 m, 5.2e-4 rad: the
    # velocity feed-forward is exact, the lag is the one-step hold at 500 Hz)
    for i in range(tr.t_ref.size):
        k = int(np.argmin(np.abs(tr.t - tr.t_ref[i])))
        assert np.linalg.norm(tr.p[k] - tr.p_ref[i]) < 1e-3
        assert ori.axis_angle(tr.R_ref[i] @ tr.R[k].T)[1] < 5e-3
    png = plot_pose_tracking(res.bag_dir, tmp_path / "scara_pick_and_place.png", tuple(v[0] for v in PICK_AND_PLACE))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- one scenario, two robots: derived default gains -----------------------------------------------------

IIWA7 = {"sim.robot": "iiwa7", "controller.robot": "iiwa7", "sim.initial_position": Q0.tolist()}


@pytest.mark.parametrize("overrides", [{}, IIWA7], ids=["planar_2r", "iiwa7"])
def test_one_scenario_runs_on_planar_2r_and_iiwa7_with_derived_gains(run_scenario, overrides) -> None:  # type: ignore[no-untyped-def]
    """arm_pid_derived_gains (no gains given): PID holds the start against gravity on either robot."""
    robot = RobotModel.from_robot(overrides.get("sim.robot", "planar_2r"))
    res = _run(run_scenario, "arm_pid_derived_gains", overrides=overrides)
    assert "derived from the believed inertia at q0" in res.stdout, res.stdout
    js = res.bag.joint_states()
    cmd = res.bag.joint_states("/joint_commands")
    q0 = js.position[0]
    assert js.t.size >= 1900
    assert np.isfinite(js.position).all()
    # bounded: gravity acts before the integral builds up. The derived gains give every joint of either
    # robot the same bandwidth, so the sag is alike on both (measured 0.051 rad on each); 0.08 rad
    assert np.abs(js.position - q0).max() < 0.08
    # within the limits without clamping (the commands sent are the law's)
    assert np.all(np.abs(cmd.effort) <= robot.effort_limit + 1e-9)
    # the integral removes the gravity offset: after 2 s (slowest closed-loop pole ~ ω/4 = 5 rad/s,
    # e^{-10} of the sag ~ 2e-6; measured 6e-7 on planar_2r, 1.9e-6 on iiwa7)
    assert np.abs(js.position[-1] - q0).max() < 1e-4


def test_uniform_gains_on_iiwa7_are_refused_before_anything_starts(run_scenario) -> None:  # type: ignore[no-untyped-def]
    res = run_scenario("arm_pid_derived_gains", overrides={**IIWA7, "controller.default_gains": "uniform"},
                       record=False)
    assert res.returncode != 0
    assert "UNSTABLE" in res.stdout and "derived defaults would be" in res.stdout, res.stdout
    assert "started controller" not in res.stdout
