"""scara_ibvs through ``rc2 launch``: rendered images -> feature_extractor -> visual_servo -> scara, with a bag.

Oracles: the scenario's own desired features and goal (config/scenarios/scara_ibvs.yaml), the ideal
exponential decay e(0) exp(-lambda t) of IBVS, the pinhole model at the goal, RobotModel's forward
kinematics on the recorded joint states, and the lockstep stamps.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from rc2_control.model import RobotModel

pytestmark = pytest.mark.integration

SCENARIO = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "scara_ibvs.yaml"
STOP = 5e-5  # ||e||^2 in normalised units (the servo's stop_threshold)
# Measured: the error follows e(0) exp(-lambda t) to within -20 % / +5 % (L at the mean of current and
# desired features decays a little faster than the ideal; the 40 ms image period and the lockstep
# command add a small lag); the band is that, doubled.
DECAY_BAND = (0.6, 1.1)
# The stop time of the ideal exponential, ln(||e0||^2 / STOP) / (2 lambda); measured ~7 % early.
STOP_TIME_REL = 0.15
# At the stop ||e|| < 7e-3 (normalised): about 7e-3 * Z = 5 mm of camera position at Z = 0.7 m.
GOAL_TOL_M = 0.01
GOAL_XY, GOAL_Z = np.array([1.2, 0.8]), 0.7


def _t(stamp: object) -> float:
    return stamp.sec + stamp.nanosec * 1e-9  # type: ignore[attr-defined]


def _check_ibvs(res, scenario: str, band: tuple[float, float]) -> tuple[np.ndarray, list, np.ndarray, dict]:
    """Assertions shared by the IBVS scenarios; returns (stamps, feature sets, s*, sim parameters)."""
    cfg = yaml.safe_load((SCENARIO.parent / f"{scenario}.yaml").read_text())
    servo = next(n for n in cfg["nodes"] if n["name"] == "visual_servo")["parameters"]
    sim = next(n for n in cfg["nodes"] if n["name"] == "sim")["parameters"]
    lam = servo["gain"]
    fx, fy = sim["camera"]["fx"], sim["camera"]["fy"]
    s_star = np.array(servo["desired_features"], dtype=float)
    assert res.returncode == 0, res.stdout
    bag = res.bag

    feats = [(_t(m.header.stamp), np.array([[p.x, p.y] for p in m.polygon.points]).reshape(-1))
             for _ns, m in bag.messages("/vision/features")]
    assert len(feats) >= 60, "expected ~75 images in 3 s at 25 Hz"
    assert all(f.size == s_star.size for _t0, f in feats), "features lost during the run"
    # every image (hence feature set) carries the stamp of a simulator state: multiples of the camera period
    period = 1.0 / sim["camera"]["rate_hz"]
    stamps = np.array([t for t, _f in feats])
    assert np.allclose(stamps / period, np.round(stamps / period), atol=1e-6)
    js = bag.joint_states("/joint_states")
    feat_ns = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _ns, m in bag.messages("/vision/features")]
    assert np.all(np.isin(np.array(feat_ns, dtype=np.int64), js.stamp_ns))
    # the servo answers each state with its stamp (lockstep; the recorder may join a few states late). A
    # state the simulator republishes while waiting (republish_period_s of wall time: a loaded machine) is
    # answered again, with the same stamp: the stamps never go back, and each state is answered.
    cmds = bag.messages("/joint_commands")
    cmd_ns = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _ns, m in cmds])
    assert np.all(np.diff(cmd_ns) >= 0)
    cmd_ns = np.unique(cmd_ns)
    assert np.array_equal(cmd_ns, js.stamp_ns[np.searchsorted(js.stamp_ns, cmd_ns[0]):][:len(cmd_ns)])
    assert len(cmd_ns) >= len(js.t) - 100

    # feature error, normalised: per-axis focal lengths
    scale = np.tile([1.0 / fx, 1.0 / fy], s_star.size // 2)
    e = np.array([np.linalg.norm((f - s_star) * scale) for _t0, f in feats])
    t0 = stamps[0]
    stop = int(np.argmax(e ** 2 < STOP)) if np.any(e ** 2 < STOP) else None
    assert stop is not None, f"never converged: final ||e||^2 = {e[-1] ** 2}"
    ideal = e[0] * np.exp(-lam * (stamps - t0))
    ratio = e[:stop] / ideal[:stop]
    assert band[0] < ratio.min() and ratio.max() < band[1], ratio
    t_ideal = math.log(e[0] ** 2 / STOP) / (2 * lam)
    assert stamps[stop] - t0 == pytest.approx(t_ideal, rel=STOP_TIME_REL)
    return stamps, feats, s_star, sim


def test_scara_ibvs_converges_exponentially_on_rendered_images(run_scenario, tmp_path) -> None:
    res = run_scenario("scara_ibvs")
    stamps, feats, s_star, sim = _check_ibvs(res, "scara_ibvs", DECAY_BAND)
    bag = res.bag
    js = bag.joint_states("/joint_states")
    # the camera (tool frame) ends at the scenario's goal
    T = RobotModel.from_robot("scara").fk(js.position[-1], "tool")
    assert np.linalg.norm(T[:2, 3] - GOAL_XY) < GOAL_TOL_M
    assert abs(T[2, 3] - GOAL_Z) < GOAL_TOL_M
    # and the extractor's pose of the square agrees: 0.7 m straight below the camera
    _ns, pose = bag.messages("/vision/object_pose")[-1]
    p = pose.pose.position
    assert np.linalg.norm([p.x, p.y, p.z - GOAL_Z]) < GOAL_TOL_M

    # the PNG plots of the feature paths and the error norm show exactly the recorded features
    from rc2_bringup.vision_plots import plot_vision

    size = (sim["camera"]["width"], sim["camera"]["height"])
    pngs, t_plot, uv_plot = plot_vision(res.bag_dir, tmp_path / "plots", s_star, size)
    assert [q.name for q in pngs] == ["feature_paths.png", "feature_error.png"]
    assert all(q.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and q.stat().st_size > 10_000 for q in pngs)
    np.testing.assert_array_equal(t_plot, stamps)
    np.testing.assert_array_equal(uv_plot.reshape(len(feats), -1), np.array([f for _t0, f in feats]))


# --- iiwa7_ibvs -------------------------------------------------------------------------------------------
# Measured ratio to the ideal exponential 1.00-1.10 (a little slower: the 6-DOF camera motion leaves the
# linear regime more than scara's 4-DOF one); the band leaves 15 % above that.
IIWA_DECAY_BAND = (0.8, 1.25)
IIWA_Q_GOAL = np.array([0.0, 0.5, 0.0, -1.5, 0.0, 1.15, 0.0])
IIWA_GOAL_RAD = math.radians(1.0)  # measured 0.17 deg at the stop (0.08 deg with the former sphere target)


def test_iiwa7_ibvs_full_6dof_camera_motion(run_scenario) -> None:
    from rc2_vision.pose import rotation_angle

    res = run_scenario("iiwa7_ibvs")
    _check_ibvs(res, "iiwa7_ibvs", IIWA_DECAY_BAND)
    js = res.bag.joint_states("/joint_states")
    model = RobotModel.from_robot("iiwa7")
    T0, T, Tg = (model.fk(q, "tool") for q in (js.position[0], js.position[-1], IIWA_Q_GOAL))
    assert np.linalg.norm(T0[:3, 3] - Tg[:3, 3]) > 0.1 and rotation_angle(T0[:3, :3], Tg[:3, :3]) > math.radians(5)
    # four coplanar points fix the camera pose: the camera ends where q* put it (not necessarily at q*)
    assert np.linalg.norm(T[:3, 3] - Tg[:3, 3]) < GOAL_TOL_M
    assert rotation_angle(T[:3, :3], Tg[:3, :3]) < IIWA_GOAL_RAD


# --- scara_pbvs ------------------------------------------------------------------------------------------
# Straight-line deviation of the camera's path (the bound): the law makes it exact; what remains is the
# pose estimate's noise on 640x480 renders of the disc plate (median 0.12 mm, <= 0.4 mm / 0.3 deg) and the
# 40 ms hold of each twist (held fixed in the world: pbvs_hold). Measured 0.46 mm (0.95 mm with the former
# red-sphere target, 1.06 mm with the twist held in camera axes).
PBVS_LINE_TOL_M = 1e-3
# Distance to the goal against d(0) exp(-lambda t) while it exceeds the estimate's noise: measured 0.75-1.0.
PBVS_DECAY_BAND = (0.5, 1.1)
PBVS_NOISE_M = 5e-3


def test_scara_pbvs_moves_the_camera_on_a_straight_line(run_scenario) -> None:
    cfg = yaml.safe_load((SCENARIO.parent / "scara_pbvs.yaml").read_text())
    lam = next(n for n in cfg["nodes"] if n["name"] == "visual_servo")["parameters"]["gain"]
    res = run_scenario("scara_pbvs")
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states("/joint_states")
    model = RobotModel.from_robot("scara")
    P = np.array([model.fk(q, "tool")[:3, 3] for q in js.position])
    goal = np.array([*GOAL_XY, GOAL_Z])
    d = (goal - P[0]) / np.linalg.norm(goal - P[0])
    rel = P - P[0]
    dist = np.linalg.norm(P - goal, axis=1)
    # on the way (the servo stops anywhere within sqrt(5e-5) = 7 mm of its estimated goal)
    on_way = dist > GOAL_TOL_M
    assert np.linalg.norm(rel - np.outer(rel @ d, d), axis=1)[on_way].max() < PBVS_LINE_TOL_M
    assert dist[-1] < GOAL_TOL_M
    far = dist > PBVS_NOISE_M
    ratio = dist[far] / (dist[0] * np.exp(-lam * (js.t[far] - js.t[0])))
    assert PBVS_DECAY_BAND[0] < ratio.min() and ratio.max() < PBVS_DECAY_BAND[1], ratio
    diag = [s.message for _ns, m in res.bag.messages("/diagnostics") for s in m.status if s.name == "visual_servo"]
    assert "hold: converged" in diag


# --- scara_pose_estimation ------------------------------------------------------------------------------
X_CO = np.array([-0.1, 0.1, 0.6, -math.pi / 3])  # 003 P10.4-10.5: the estimated relative pose
POSE_TOL_M, POSE_TOL_RAD = 1e-3, math.radians(0.1)  # measured 0.07 mm, 0.04 deg (640x480 sphere centroids)


def test_scara_pose_estimation_003_p10_4(run_scenario) -> None:
    """Pose of P1 P2 by the inverse-image-Jacobian estimator on rendered images (K_s = 160, T_s = 1 ms).

    Oracle for the first image: the same 30 steps from x_hat(0) on the model's exact features (the
    estimator is deterministic; the image adds < 0.1 px); after warm starts: the manual's x_c,o.
    """
    from rc2_vision.pose import IterativePoseEstimator, features_of_pose4

    res = run_scenario("scara_pose_estimation")
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states("/joint_states")
    assert np.abs(js.position - js.position[0]).max() < 1e-9  # exact gravity compensation: the camera is still
    poses = res.bag.messages("/vision/object_pose")
    # Every image has its pose, the first ones too: the camera stream is transient-local (an extractor that
    # matched the simulator after its first images still gets them; this scenario has no servo that waits).
    def ns(m: object) -> int:
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec  # type: ignore[attr-defined,no-any-return]

    pose_ns = np.array([ns(m) for _t, m in poses])
    truth_ns = np.array([ns(m) for _t, m in res.bag.messages("/ground_truth/object_pose")])
    assert len(truth_ns) == 26  # 1 s at 25 Hz, images 0..25
    # the last image may come as the run ends, before the extractor has answered it
    assert len(pose_ns) >= len(truth_ns) - 1, (len(pose_ns), len(truth_ns))
    np.testing.assert_array_equal(pose_ns, truth_ns[:len(pose_ns)])

    def x_of(m: object) -> np.ndarray:
        p, o = m.pose.position, m.pose.orientation  # type: ignore[attr-defined]
        return np.array([p.x, p.y, p.z, 2 * math.atan2(o.z, o.w)])

    P = np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])  # P2 first, as in the scenario
    est = IterativePoseEstimator(P, np.array([0.0, 0.0, 1.0, 0.0]), gain=160.0, dt=1e-3)
    est.run(features_of_pose4(X_CO, P), 30)
    first = x_of(poses[0][1])
    np.testing.assert_allclose(first, est.x_hat, atol=1e-3)  # ~1.5 mm left after 30 steps, matched to 1 mm
    assert np.linalg.norm(first - X_CO) > 5e-4  # ... and genuinely not converged yet
    last = x_of(poses[-1][1])
    assert np.linalg.norm(last[:3] - X_CO[:3]) < POSE_TOL_M
    assert abs(last[3] - X_CO[3]) < POSE_TOL_RAD


# --- fixed_camera_ibvs -----------------------------------------------------------------------------------
# Eye-to-hand: a camera fixed in the world, the target (a plate with four coloured discs) on scara's tool.
# Measured ratio to the ideal exponential 0.82-1.00 (the mean-L law, as in scara_ibvs), stop 4 % early.
FIXED_DECAY_BAND = (0.6, 1.1)
FIXED_GOAL = np.array([1.2, 0.8, 0.65])  # the tool where the discs project to s* (the scenario's description)
# The extractor's pose against the simulator's ground truth, every image: measured <= 1.4 mm and <= 2.1 deg
# (320x240, a 0.12 m square 0.6 m away: discs of ~6 px radius; the tilt is the poorly conditioned part),
# median 0.24 mm. The tolerances are those, with a margin of about half.
FIXED_POSE_TOL_M, FIXED_POSE_TOL_DEG = 2e-3, 3.0


def _pose(m: object) -> tuple[np.ndarray, np.ndarray]:
    p, o = m.pose.position, m.pose.orientation  # type: ignore[attr-defined]
    x, y, z, w = o.x, o.y, o.z, o.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return np.array([p.x, p.y, p.z]), R


def test_fixed_camera_ibvs_eye_to_hand(run_scenario, tmp_path) -> None:
    from rc2_vision.pose import rotation_angle

    res = run_scenario("fixed_camera_ibvs")
    stamps, feats, s_star, sim = _check_ibvs(res, "fixed_camera_ibvs", FIXED_DECAY_BAND)
    bag = res.bag
    js = bag.joint_states("/joint_states")
    T = RobotModel.from_robot("scara").fk(js.position[-1], "tool")
    assert np.linalg.norm(T[:3, 3] - FIXED_GOAL) < GOAL_TOL_M
    # the camera did not move (it is fixed); the target did: the tool travelled > 5 cm
    T0 = RobotModel.from_robot("scara").fk(js.position[0], "tool")
    assert np.linalg.norm(T0[:3, 3] - FIXED_GOAL) > 0.05

    # vision/object_pose against ground_truth/object_pose, image by image (same stamps)
    def key(m: object) -> int:
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec  # type: ignore[attr-defined,no-any-return]

    truth = {key(m): _pose(m) for _ns, m in bag.messages("/ground_truth/object_pose")}
    est = [(key(m), _pose(m)) for _ns, m in bag.messages("/vision/object_pose")]
    assert len(est) >= 60 and all(k in truth for k, _p in est)
    dp = [np.linalg.norm(p - truth[k][0]) for k, (p, _R) in est]
    da = [math.degrees(rotation_angle(R, truth[k][1])) for k, (_p, R) in est]
    assert max(dp) < FIXED_POSE_TOL_M and max(da) < FIXED_POSE_TOL_DEG, (max(dp), max(da))

    from rc2_bringup.vision_plots import plot_vision

    size = (sim["camera"]["width"], sim["camera"]["height"])
    pngs, t_plot, uv_plot = plot_vision(res.bag_dir, tmp_path / "plots", s_star, size)
    assert all(q.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and q.stat().st_size > 10_000 for q in pngs)
    np.testing.assert_array_equal(t_plot, stamps)
    np.testing.assert_array_equal(uv_plot.reshape(len(feats), -1), np.array([f for _t0, f in feats]))


# --- scara_pbvs_torque -----------------------------------------------------------------------------------
# PD + gravity PBVS on the torque-controlled scara (003 P10.6-10.7). Oracle: the true camera pose from the
# forward kinematics of the recorded states, and the Lyapunov function of 003's argument,
# V = 1/2 qd^T M(q) qd + 1/2 e^T K_p e with e the true pose error: V_dot = -qd^T J^T K_d J qd <= 0.
# Measured: V falls from 5.73 to 1.1e-3 (J) in 3 s, never rising by more than 3.1e-4 above its running
# minimum (what the pose estimate's noise, ~0.15 mm, and the 40 ms hold of each image's error feed in);
# ||e||^2 < 5e-5 from 1.62 s on; the camera ends 1.7 mm from the goal, with g(q) as the torque.
TORQUE_V_RISE = 1e-3  # [J], three times the measured rise
TORQUE_V_END_REL = 5e-3  # V(end) / V(0), measured 2e-4
TORQUE_SETTLED_S = 2.0  # ||e||^2 < 5e-5 from here on (measured from 1.62 s)
TORQUE_GOAL_TOL_M = 5e-3  # measured 1.7 mm


def test_scara_pbvs_torque_pd_gravity(run_scenario) -> None:
    from rc2_sim.camera import pose_matrix
    from rc2_vision.control import pbvs_error

    cfg = yaml.safe_load((SCENARIO.parent / "scara_pbvs_torque.yaml").read_text())
    nodes = {n["name"]: n["parameters"] for n in cfg["nodes"]}
    servo, plate = nodes["visual_servo"], nodes["sim"]["target"]["plate"]
    res = run_scenario("scara_pbvs_torque")
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states("/joint_states")
    model = RobotModel.from_robot("scara")
    T_wo = pose_matrix(plate["position"], plate["rpy"])
    T_cso = pose_matrix(servo["desired_pose_xyz"], servo["desired_pose_rpy"])
    kp = np.array([servo["pd_kp"]] * 3 + [servo["pd_kp_angular"]] * 3)
    V, E2 = [], []
    for q, qd in zip(js.position, js.velocity):
        T_co = np.linalg.inv(model.fk(q, "tool")) @ T_wo
        tr, tu = pbvs_error(T_co, T_cso)
        R = (T_cso @ np.linalg.inv(T_co))[:3, :3]
        e = -np.concatenate([R.T @ tr, tu])
        V.append(0.5 * qd @ model.inertia(q) @ qd + 0.5 * e @ (kp * e))
        E2.append(e @ e)
    V_arr, E2_arr = np.array(V), np.array(E2)
    assert (V_arr - np.minimum.accumulate(V_arr)).max() < TORQUE_V_RISE
    assert V_arr[-1] < TORQUE_V_END_REL * V_arr[0]
    assert E2_arr[0] > 1e-3 and E2_arr[js.t >= TORQUE_SETTLED_S].max() < STOP
    T = model.fk(js.position[-1], "tool")
    goal = (T_wo @ np.linalg.inv(T_cso))[:3, 3]
    assert np.linalg.norm(T[:3, 3] - goal) < TORQUE_GOAL_TOL_M
    # the commands are efforts within the URDF limits, and at the goal what holds the arm: g(q)
    cmds = res.bag.messages("/joint_commands")
    eff = np.array([list(m.effort) for _ns, m in cmds])
    assert eff.shape[1] == 4 and np.all(np.abs(eff) <= np.asarray(model.effort_limit) + 1e-9)
    np.testing.assert_allclose(eff[-1], model.gravity(js.position[-1]), atol=5.0)  # measured 2 N m on joint 1


# --- IBVS with L at the desired features, in the linear regime --------------------------------------------
# scara_ibvs from 1.4 cm / 2.9 deg off the goal (tool at [1.21, 0.79, 0.68, 0.05]): the feature error of the
# sampled law (each image's twist held for one camera period T) is e_k = e_0 (1 - lambda T)^k, the exact
# discretisation of e_dot = -lambda e at the image rate; it lies 0.944 below e_0 exp(-lambda t) at the stop
# (30 images), which the 10 % would not leave room for. Measured ratio to (1 - lambda T)^k: 0.91-1.00, noise of
# the disc centroids (~0.1 px) on an error of a few px at the end.
LINEAR_Q0 = [-0.18493504078086523, 1.526682019916985, 0.18, -1.29174697913612]
LINEAR_DECAY_TOL = 0.10  # the 10 %


def test_scara_ibvs_with_desired_interaction_follows_the_exponential(run_scenario) -> None:
    cfg = yaml.safe_load(SCENARIO.read_text())
    servo = next(n for n in cfg["nodes"] if n["name"] == "visual_servo")["parameters"]
    lam, period = servo["gain"], servo["image_period_s"]
    f_px = next(n for n in cfg["nodes"] if n["name"] == "sim")["parameters"]["camera"]["fx"]  # = fy
    s_star = np.array(servo["desired_features"], dtype=float)
    res = run_scenario("scara_ibvs", duration=1.5, overrides={"visual_servo.interaction": "desired",
                                                               "sim.initial_position": LINEAR_Q0})
    assert res.returncode == 0, res.stdout
    feats = [(_t(m.header.stamp), np.array([[p.x, p.y] for p in m.polygon.points]).reshape(-1))
             for _ns, m in res.bag.messages("/vision/features")]
    stamps = np.array([t for t, _f in feats])
    assert np.allclose(np.diff(stamps), period, atol=1e-6)  # every image, none dropped
    e = np.array([np.linalg.norm((f - s_star) / f_px) for _t0, f in feats])
    stop = int(np.argmax(e ** 2 < STOP))
    assert e[stop] ** 2 < STOP, f"never converged: final ||e||^2 = {e[-1] ** 2}"
    k = np.arange(stop)
    ratio = e[:stop] / (e[0] * (1.0 - lam * period) ** k)
    assert np.abs(ratio - 1.0).max() < LINEAR_DECAY_TOL, ratio
    # the stop comes when the sampled exponential says: ln(||e0||^2 / STOP) / (-2 ln(1 - lambda T)) images
    k_ideal = math.log(e[0] ** 2 / STOP) / (-2.0 * math.log(1.0 - lam * period))
    assert abs(stop - k_ideal) <= 2.0
    # and the servo then holds: zero twist, "converged"
    diag = [s.message for _ns, m in res.bag.messages("/diagnostics") for s in m.status if s.name == "visual_servo"]
    assert "hold: converged" in diag
