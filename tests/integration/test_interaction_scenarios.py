"""Interaction control through ``rc2 launch``: compliant contact and F/T sensing in the sim node, the force
laws in the controller node (003 Problem 9.10, scenario ``planar_2r_hybrid_force_velocity``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]

THETA = -math.pi / 4  # the plane's pitch (rpy [0, -pi/4, 0]): contact frame axes in the world x-z plane
N_C = np.array([math.sin(THETA), 0.0, math.cos(THETA)])  # outward normal (local +z)
X_C = np.array([math.cos(THETA), 0.0, -math.sin(THETA)])  # direction of the desired motion (local +x)
FORCE_TOL = 0.01  # issue 14: -50 N within 1 % at steady state
VEL_TOL = 2e-3  # [m/s] issue 14: velocity error along the surface after the transient
STEADY_S = 1.5  # force loop: omega_n = 10 rad/s, zeta = 0.8 -> settled well before (bench: 1 % at 0.63 s)


def test_hybrid_force_velocity_holds_50_newtons_while_sliding(run_scenario, tmp_path) -> None:
    res = run_scenario("planar_2r_hybrid_force_velocity")
    assert res.returncode == 0, res.stdout
    # the F/T reading comes with every state, from state 0, and the launcher counts it (2.5 s at 1 kHz)
    assert "/ft_sensor/wrench 2501/2501 steps" in res.stdout, res.stdout
    contact = [m for _t, m in res.bag.messages("/ground_truth/contact")]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in contact])
    f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in contact])
    steady = t >= STEADY_S
    f_n = f[steady] @ N_C  # the environment pushes the tip back along the normal: +50 N on the robot
    assert np.all(np.abs(f_n - 50.0) <= FORCE_TOL * 50.0), (f_n.min(), f_n.max())
    poses = [m for _t, m in res.bag.messages("/controller/ee_pose")]
    tp = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in poses])
    x = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in poses])
    v = np.diff(x, axis=0) / np.diff(tp)[:, None]
    v_t = v[tp[1:] >= STEADY_S] @ X_C
    assert np.all(np.abs(v_t - 0.1) < VEL_TOL), (v_t.min(), v_t.max())
    # the F/T sensor reports with every state, stamped like it
    n_ft = len(res.bag.raw_messages("/ft_sensor/wrench"))
    assert n_ft == len(res.bag.joint_states().t)
    check_ft_equals_ground_truth(res.bag)
    # the documented plot: components in the plane's frame, velocity error against 0.1 m/s along x_c
    series = check_plots(res.bag_dir, tmp_path / "plots", frame_rpy=(0.0, THETA, 0.0), velocity=tuple(0.1 * X_C))
    late = series["t"][1:] >= STEADY_S
    assert np.abs(series["velocity_error"][late][:, 0]).max() < VEL_TOL
    f_c = series["force"][series["t_force"] >= STEADY_S][:, 2]  # local z = the normal (003's y_c)
    assert np.all(np.abs(f_c - 50.0) <= FORCE_TOL * 50.0)


# ---------------------------------------------------------------------------------------- helpers
PNG_MIN_BYTES = 10_000  # a blank 6.4 x 3.4 in figure at 110 dpi with axes only is ~8 kB; curves add more


def check_plots(bag_dir: Path, out: Path, **kwargs) -> dict[str, np.ndarray]:
    """rc2_bringup.interaction_plots on the run's bag: three real PNGs of the series that were recorded."""
    from rc2_bringup.interaction_plots import OUTPUTS, plot_interaction

    paths, series = plot_interaction(bag_dir, out, **kwargs)
    assert [q.name for q in paths] == list(OUTPUTS)
    for q in paths:
        data = q.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > PNG_MIN_BYTES, (q, len(data))
    assert np.ptp(series["error"], axis=0).max() > 1e-3  # the tip moved: the curves are not flat
    return series


def stamps(msgs: list) -> np.ndarray:
    return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])


def contact_forces(bag) -> tuple[np.ndarray, np.ndarray]:
    """(t, F_r world (K, 3)) of ground_truth/contact: the force the environment exerts on the robot."""
    msgs = [m for _t, m in bag.messages("/ground_truth/contact")]
    return stamps(msgs), np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in msgs])


def tip_positions(bag) -> tuple[np.ndarray, np.ndarray]:
    """(t, r world (K, 3)) of controller/ee_pose (the forward kinematics of each measured state)."""
    msgs = [m for _t, m in bag.messages("/controller/ee_pose")]
    return stamps(msgs), np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in msgs])


def tip_orientations(bag) -> tuple[np.ndarray, np.ndarray]:
    """(t, (K, 3, 3) rotation matrices) of controller/ee_pose."""
    out, ts = [], []
    for _t, m in bag.messages("/controller/ee_pose"):
        ts.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)
        o = m.pose.orientation
        w, x, y, z = o.w, o.x, o.y, o.z
        out.append([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return np.array(ts), np.array(out)


def scenario_params(name: str) -> dict:
    """The sim and controller parameters of a scenario YAML (the values the closed forms use)."""
    import yaml

    doc = yaml.safe_load((ROOT / "config" / "scenarios" / f"{name}.yaml").read_text())
    return {n["name"]: n["parameters"] for n in doc["nodes"]}


def rpy(angles) -> np.ndarray:
    from rc2_control.interaction import rpy_matrix

    return rpy_matrix(tuple(angles))


# ---------------------------------------------------------------------------------------- impedance
R_E_TOL = 1e-4  # [m] issue 14: steady contact position = r_E (explicit model; unit-level measured 4e-8 m)
WN_ZETA_TOL = 0.05  # issue 14: fitted omega_n, zeta within 5 % of the designed ones
REST_S = 0.2  # the last 0.2 s of a run count as "at rest" (slowest mode of the run decays by e^-2 before)


def fit_second_order(e: np.ndarray, dt: float) -> tuple[float, float]:
    """ω_n, ζ of a sampled free response e_k of ë + 2ζω_n ė + ω_n² e = 0 (least squares on
    e_{k+2} = a1 e_{k+1} + a2 e_k, exact for a sampled second-order free response)."""
    X = np.column_stack([e[1:-1], e[:-2]])
    a1, a2 = np.linalg.lstsq(X, e[2:], rcond=None)[0]
    z = np.roots([1.0, -a1, -a2]).astype(complex)
    s = np.log(z[0]) / dt
    return float(abs(s)), float(-s.real / abs(s))


def test_impedance_wall_rests_at_r_E(run_scenario, tmp_path) -> None:
    """003 P9.3: impedance in the plane's frame (stiff along x_c, compliant along y_c) against the 45 deg plane:
    the tip rests at r_E = (K_m + K_e)⁻¹ (K_m r_d + K_e r_e) (002 eq. (149)), the force is K_e (r_e - r_E)."""
    from rc2_control.interaction import impedance_equilibrium, plane_stiffness

    name = "planar_2r_impedance_wall"
    p = scenario_params(name)
    res = run_scenario(name)
    assert res.returncode == 0, res.stdout
    check_plots(res.bag_dir, tmp_path / "plots", frame_rpy=tuple(p["controller"]["gains"]["frame_rpy"]),
                desired=p["controller"]["setpoint"]["pose"])
    g, wall = p["controller"]["gains"], p["sim"]["contact"]["surface"]["wall"]
    R = rpy(g["frame_rpy"])[np.ix_([0, 2], [0, 2])]
    K_m = R @ np.diag(g["kp"]) @ R.T
    n = rpy(wall["rpy"])[:, 2][[0, 2]]
    r_d = np.array(p["controller"]["setpoint"]["pose"])[[0, 2]]
    r_e = np.array(wall["position"])[[0, 2]]
    r_E = impedance_equilibrium(K_m, plane_stiffness(n, wall["stiffness"]), r_d, r_e)
    t, r = tip_positions(res.bag)
    rest = t >= t[-1] - REST_S
    err = np.linalg.norm(r[rest][:, [0, 2]] - r_E, axis=1)
    assert err.max() < R_E_TOL, err.max()
    tf, f = contact_forces(res.bag)
    f_E = wall["stiffness"] * (n @ (r_e - r_E)) * n  # the environment's spring at r_E
    # R_E_TOL of position is K_e R_E_TOL = 0.5 N of force
    assert np.abs(f[tf >= tf[-1] - REST_S][:, [0, 2]] - f_E).max() < wall["stiffness"] * R_E_TOL
    assert 9.0 < float(np.linalg.norm(f_E)) < 9.2  # the 9.1 N the scenario describes


def test_impedance_free_space_step_has_the_designed_wn_and_zeta(run_scenario) -> None:
    """The same scenario with a wall of zero stiffness: M_m ë + D_m ė + K_m e = 0 decouples along the impedance
    frame's axes; the fitted ω_n, ζ of each are sqrt(K/M), D/(2 sqrt(K M)) within 5 %."""
    name = "planar_2r_impedance_wall"
    p = scenario_params(name)
    res = run_scenario(name, duration=0.8, overrides={"sim.contact.surface.wall.stiffness": 0.0,
                                                      "sim.contact.surface.wall.damping": 0.0})
    assert res.returncode == 0, res.stdout
    _tf, f = contact_forces(res.bag)
    assert np.all(f == 0.0)  # free space
    g = p["controller"]["gains"]
    R = rpy(g["frame_rpy"])
    r_d = np.array(p["controller"]["setpoint"]["pose"])
    t, r = tip_positions(res.bag)
    dt = float(np.median(np.diff(t)))
    for axis, col in enumerate((0, 2)):  # x_c, y_c
        e = (r - r_d) @ R[:, col]
        m, k, d = g["mass"][axis], g["kp"][axis], g["kd"][axis]
        wn, zeta = math.sqrt(k / m), d / (2.0 * math.sqrt(k * m))
        w_fit, z_fit = fit_second_order(e, dt)
        assert abs(w_fit - wn) < WN_ZETA_TOL * wn, (col, w_fit, wn)
        assert abs(z_fit - zeta) < WN_ZETA_TOL * zeta, (col, z_fit, zeta)


# ---------------------------------------------------------------------------------------- admittance
ADMITTANCE_TOL = 1e-8  # [m] e_c from the bag vs the exact discretised model fed the bag's force (round-off)


def test_admittance_reference_is_displaced_as_the_model_predicts(run_scenario, tmp_path) -> None:
    """The displaced reference r_c - r_d = e_c (controller/estimate) at every step is the admittance model's
    exact zero-order-hold response to the measured force of the step before; at rest r = r_d + K_a⁻¹ F_r."""
    from rc2_control.interaction import expm

    name = "planar_2r_admittance_wall"
    p = scenario_params(name)
    res = run_scenario(name)
    assert res.returncode == 0, res.stdout
    check_plots(res.bag_dir, tmp_path / "plots", desired=p["controller"]["setpoint"]["pose"])
    g = p["controller"]["gains"]
    m, d, k = g["mass"][0], g["kd"][0], g["kp"][0]
    tf, f = contact_forces(res.bag)
    F = f[:, [0, 2]]
    e_c = np.array([list(msg.data) for _t, msg in res.bag.messages("/controller/estimate")])
    assert e_c.shape == (len(tf), 2)
    dt = float(np.median(np.diff(tf)))
    A = np.array([[0.0, 1.0, 0.0], [-k / m, -d / m, 1.0 / m], [0.0, 0.0, 0.0]])
    E = expm(A * dt)
    x = np.zeros((2, 2))  # per axis (e_c, ė_c)
    pred = np.zeros_like(e_c)
    for i in range(1, len(tf)):
        x = x @ E[:2, :2].T + np.outer(F[i - 1], E[:2, 2])
        pred[i] = x[:, 0]
    assert np.abs(e_c - pred).max() < ADMITTANCE_TOL, np.abs(e_c - pred).max()
    assert np.abs(F).max() > 5.0  # the wall pushed back: a real displacement was tested
    # at rest the inner loop has brought the tip onto r_c = r_d + K_a⁻¹ F_r
    _t, r = tip_positions(res.bag)
    r_d = np.array(p["controller"]["setpoint"]["pose"])[[0, 2]]
    assert np.linalg.norm(r[-1, [0, 2]] - (r_d + F[-1] / k)) < R_E_TOL
    assert np.linalg.norm(e_c[-1] - F[-1] / k) < R_E_TOL


# ---------------------------------------------------------------------------------------- force control
FORCE_REL_TOL = 0.01  # issue 14 style: the force reaches its set-point within 1 % at steady state


def test_planar_3r_force_control_reaches_the_set_point(run_scenario, tmp_path) -> None:
    """PI force loop with an inner position loop on the redundant planar_3r: the force on the wall (h_e = -F_r)
    is f_d = (15, 0) N at steady state (1 % of |f_d|), the tip at rest; F/T = ground truth."""
    name = "planar_3r_force_control_inner_loop"
    p = scenario_params(name)
    res = run_scenario(name)
    assert res.returncode == 0, res.stdout
    check_plots(res.bag_dir, tmp_path / "plots")
    f_d = np.array(p["controller"]["gains"]["force"])
    tf, f = contact_forces(res.bag)
    rest = tf >= tf[-1] - REST_S
    h_e = -f[rest][:, [0, 2]]
    assert np.abs(h_e - f_d).max() < FORCE_REL_TOL * np.linalg.norm(f_d), np.abs(h_e - f_d).max()
    t, r = tip_positions(res.bag)
    v = np.diff(r, axis=0) / np.diff(t)[:, None]
    assert np.abs(v[t[1:] >= t[-1] - REST_S]).max() < 1e-3
    check_ft_equals_ground_truth(res.bag)


# [m] the force loop's displacement r_F saturates here (set below the default 0.1 m: planar_3r starts 0.1 m
# short of its full reach, where J is singular)
MAX_OFFSET = 0.05
EFFORT_LIMIT = 100.0  # [N m] planar_3r URDF effort limit


def controller_status(bag) -> dict[str, float]:
    """Last value of every numeric key the controller put on /diagnostics."""
    out: dict[str, float] = {}
    for _, msg in bag.messages("/diagnostics"):
        for st in msg.status:
            if "controller" in st.name:
                for kv in st.values:
                    try:
                        out[kv.key] = float(kv.value)
                    except ValueError:
                        pass
    return out


def test_force_control_without_contact_saturates_safely(run_scenario) -> None:
    """Contact never made (a wall of zero stiffness): the PI force loop saturates at max_offset (anti-windup),
    the tip stops within max_offset of the set-point, the torques stay finite and within the effort limit
    (never clamped), and /diagnostics counts the saturated steps."""
    name = "planar_3r_force_control_inner_loop"
    res = run_scenario(name, duration=1.0, overrides={"sim.contact.surface.wall.stiffness": 0.0,
                                                      "sim.contact.surface.wall.damping": 0.0,
                                                      "controller.gains.max_offset": MAX_OFFSET})
    assert res.returncode == 0, res.stdout
    _tf, f = contact_forces(res.bag)
    assert np.all(f == 0.0)
    u = np.array([list(m.effort) for _t, m in res.bag.messages("/joint_commands")])
    assert len(u) > 900 and np.all(np.isfinite(u))
    assert np.abs(u).max() < EFFORT_LIMIT
    _t, r = tip_positions(res.bag)
    assert np.abs(r[:, 0] - r[0, 0]).max() < MAX_OFFSET + 1e-3  # r_F clamped; the critically damped inner loop
    assert r[-1, 0] - r[0, 0] > 0.9 * MAX_OFFSET  # it did push towards the missing wall
    status = controller_status(res.bag)
    assert status.get("saturated_steps", 0.0) > 0.0, status
    assert "clamped_steps" not in status


FT_TOL = 1e-9  # issue 14: noiseless F/T = ground-truth contact wrench [N, N m]
FT_DIR_TOL = 1e-6  # [rad] the sensor frame's orientation: pybullet's link state vs Pinocchio's fk of the state


def check_ft_equals_ground_truth(bag) -> None:
    """ft_sensor/wrench (sensor frame = the contact link's frame, at the contact point) against
    ground_truth/contact (world): same magnitude to 1e-9 N, no moment about the point, and the same
    direction once rotated by the orientation of controller/ee_pose."""
    ft = [m for _t, m in bag.messages("/ft_sensor/wrench")]
    gt = [m for _t, m in bag.messages("/ground_truth/contact")]
    assert len(ft) == len(gt) > 0
    np.testing.assert_array_equal(stamps(ft), stamps(gt))
    fs = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in ft])
    ms = np.array([[m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z] for m in ft])
    fg = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in gt])
    mg = np.array([[m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z] for m in gt])
    assert np.abs(np.linalg.norm(fs, axis=1) - np.linalg.norm(fg, axis=1)).max() < FT_TOL
    assert np.abs(ms).max() < FT_TOL and np.abs(mg).max() < FT_TOL
    tR, R = tip_orientations(bag)
    idx = np.searchsorted(stamps(ft), tR)  # the states the controller answered (all but possibly the last)
    assert len(tR) >= len(ft) - 1 and np.array_equal(stamps(ft)[idx], tR)
    f_world = np.einsum("kij,kj->ki", R, fs[idx])
    fg = fg[idx]
    big = np.linalg.norm(fg, axis=1) > 1.0
    assert big.any()
    assert np.abs(f_world[big] - fg[big]).max() < FT_DIR_TOL * np.linalg.norm(fg, axis=1).max()


# ---------------------------------------------------------------------------------------- iiwa7 6-D
def test_iiwa7_impedance_table_rests_at_the_6d_equilibrium(run_scenario, tmp_path) -> None:
    """impedance_pose on a table: at rest K_m (r_d - r) + F_r = 0 with F_r = K_e (r_e - r) n, i.e. r = r_E
    (002 eq. (149)), and K_o log(R_d Rᵀ) + μ_r = 0 with no moment at the tool origin: R = R(0)."""
    from rc2_control.interaction import impedance_equilibrium, plane_stiffness

    name = "iiwa7_impedance_table"
    p = scenario_params(name)
    res = run_scenario(name)
    assert res.returncode == 0, res.stdout
    check_plots(res.bag_dir, tmp_path / "plots", desired=p["controller"]["setpoint"]["pose"])
    g, table = p["controller"]["gains"], p["sim"]["contact"]["surface"]["table"]
    K_m = g["kp"][0] * np.eye(3)
    r_d = np.array(p["controller"]["setpoint"]["pose"])
    r_e = np.array(table["position"])
    n = np.array([0.0, 0.0, 1.0])
    r_E = impedance_equilibrium(K_m, plane_stiffness(n, table["stiffness"]), r_d, r_e)
    t, r = tip_positions(res.bag)
    rest = t >= t[-1] - REST_S
    assert np.linalg.norm(r[rest] - r_E, axis=1).max() < R_E_TOL
    tf, f = contact_forces(res.bag)
    f_E = table["stiffness"] * (n @ (r_e - r_E)) * n
    assert np.abs(f[tf >= tf[-1] - REST_S] - f_E).max() < table["stiffness"] * R_E_TOL
    assert 18.0 < f_E[2] < 18.4  # the 18.2 N the scenario describes
    _tR, Rk = tip_orientations(res.bag)
    from rc2_control.interaction import rotation_log

    tilt = max(float(np.linalg.norm(rotation_log(Rk[0] @ Rk[i].T))) for i in np.flatnonzero(rest))
    assert tilt < 1e-4  # [rad] orientation held: no moment about the tool origin
    check_ft_equals_ground_truth(res.bag)
