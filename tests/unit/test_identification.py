"""Dynamic parameter identification (rc2_control.identification, rc2 identify): the excitation trajectory,
filtered differentiation, weighted least squares, and the whole pipeline on data of a pure simulation
(rc2_sim.physics.Simulation, sensor noise added) against the URDF's true base parameters; the command on a
bag written from the same data.

References: 002 §6 (eqs. (50)-(53), §6.1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as Time
from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__JointState as JointState
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__Header as Header

from rc2_bringup import bagio, identify_cli
from rc2_control import identification as idn
from rc2_control.dynamics_extras import base_parameters
from rc2_control.model import RobotModel
from rc2_core.robots import load_robot_spec
from rc2_sim.physics import Simulation

DT = 1e-3  # [s] simulator step = sample period
Q_NOISE = 1e-4  # [rad] position sensor noise (a 16-bit encoder over 2π rad has a 1e-4 rad step)
TAU_NOISE = 0.05  # [N m] torque sensor noise
RANGE = (1.5, 1.5)  # [rad] half-width of the excitation around q = 0
QD_MAX = (2.0, 2.0)  # [rad/s]
# Estimate vs truth: the estimate's own standard deviation is ~1e-4 (measured 1.5e-5 to 8e-5); filtering
# and differentiation add a bias of the same order. 2e-3 absolute on parameters of O(0.1-1) is 0.2-2 %.
PARAM_TOL = 2e-3
PREDICTION_REL_TOL = 0.01  # validation RMS torque error / RMS torque: measured ~5e-4 (joint 1), 2e-3 (joint 2)
FD_TOL = 1e-5  # central differences (h = 1e-5) of the closed-form Fourier series


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_robot("planar_2r")


def simulate(model: RobotModel, traj: idn.FourierTrajectory, duration_s: float, seed: int,
             friction: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Track ``traj`` by computed torque in the pure simulator; (q + noise, τ + noise, noiseless q)."""
    rng = np.random.default_rng(seed)
    n_steps = round(duration_s / DT)
    q0, qd0, _ = traj.eval(0.0)
    Q, TAU = np.zeros((n_steps, 2)), np.zeros((n_steps, 2))
    with Simulation(load_robot_spec("planar_2r").urdf_path, dt=DT, initial_position=tuple(q0),
                    initial_velocity=tuple(qd0), viscous_friction=(friction,)) as sim:
        for k in range(n_steps):
            qr, qdr, qddr = traj.eval(k * DT)
            u = model.inverse_dynamics(sim.q, sim.qd, qddr + 400 * (qr - sim.q) + 40 * (qdr - sim.qd))
            u += friction * sim.qd
            Q[k], TAU[k] = sim.q, u
            sim.step(u)
    return Q + rng.normal(scale=Q_NOISE, size=Q.shape), TAU + rng.normal(scale=TAU_NOISE, size=TAU.shape), Q


def test_fourier_excitation_derivatives_and_bounds(model: RobotModel) -> None:
    traj = idn.FourierTrajectory.random([0.2, -0.1], RANGE, QD_MAX, harmonics=5, period_s=5.0, seed=3, model=model)
    t = np.linspace(0, traj.period, 5001)
    q, qd, _ = traj.eval(t)
    assert np.all(np.abs(q - [0.2, -0.1]) <= np.array(RANGE) * 2 + 1e-9)  # centred on its mean, inside ±range
    assert np.all(np.abs(qd) <= np.array(QD_MAX) + 1e-9)
    assert np.isclose(np.abs(qd).max(axis=0), QD_MAX, rtol=1e-2).any() or np.isclose(
        np.abs(q - q.mean(axis=0)).max(axis=0), RANGE, rtol=1e-2).any()  # scaled to touch a bound
    h = 1e-5
    for tk in (0.3, 1.7, 4.2):
        qp, qdp, _ = traj.eval(tk + h)
        qm, qdm, _ = traj.eval(tk - h)
        _, qd0, qdd0 = traj.eval(tk)
        assert np.allclose((qp - qm) / (2 * h), qd0, atol=FD_TOL)
        assert np.allclose((qdp - qdm) / (2 * h), qdd0, atol=FD_TOL)
    qe, _, _ = traj.eval(traj.period)
    assert np.allclose(qe, traj.eval(0.0)[0], atol=1e-9)  # periodic


def test_filtered_second_difference_is_the_simulator_acceleration(model: RobotModel) -> None:
    """For semi-implicit Euler data (q_{k+1} = q_k + dt q̇_{k+1}) the second difference of q is exactly the
    acceleration of step k; after the low-pass it stays within the excitation's own filtering error."""
    traj = idn.FourierTrajectory.random([0.0, 0.0], RANGE, QD_MAX, harmonics=3, period_s=5.0, seed=1)
    _, _, q = simulate(model, traj, 3.0, seed=0)
    qdd_exact = (q[2:] - 2 * q[1:-1] + q[:-2]) / DT**2
    _, _, qdd_f = idn.filtered_derivatives(q, DT, cutoff_hz=20.0)
    inner = slice(300, -300)  # drop the filter's edge transients (3 / cutoff s)
    assert np.abs(qdd_f[1:-1][inner] - qdd_exact[inner]).max() < 0.01 * np.abs(qdd_exact).max()


def test_weighted_least_squares_on_a_synthetic_linear_model() -> None:
    """Heteroscedastic noise (joint 2 ten times noisier): the WLS estimate is unbiased, its σ per joint is
    recovered, and the covariance predicts the actual error (chi-square of the error within reason)."""
    rng = np.random.default_rng(0)
    N, p = 4000, 4
    W = rng.normal(size=(2 * N, p))
    x_true = np.array([1.0, -2.0, 0.5, 3.0])
    noise = rng.normal(size=(N, 2)) * [0.01, 0.1]
    fit = idn.weighted_least_squares(W, (W @ x_true).reshape(N, 2) + noise, 2)
    assert np.allclose(fit.sigma, [0.01, 0.1], rtol=0.05)  # 4000 samples: σ known to ~1/sqrt(2N) ~ 1 %
    z = (fit.estimate - x_true) / fit.std
    assert np.all(np.abs(z) < 4.0)  # each within 4 standard deviations
    assert fit.condition_number < 10.0


def test_identification_recovers_the_urdf_base_parameters(model: RobotModel) -> None:
    """The whole pipeline on noisy simulated data: estimate ≈ URDF base parameters, a small condition number,
    and the torque of a different trajectory predicted to within 1 % (002 §6)."""
    traj = idn.FourierTrajectory.random([0.0, 0.0], RANGE, QD_MAX, harmonics=5, period_s=5.0, seed=1, model=model)
    Q, TAU, _ = simulate(model, traj, 10.0, seed=0)
    ident = idn.identify(model, DT, Q, TAU, cutoff_hz=5.0)
    true = base_parameters(model).values(model.parameters())
    assert ident.base.count == 6
    assert np.abs(ident.fit.estimate - true).max() < PARAM_TOL
    assert ident.fit.condition_number < 100.0
    assert np.all(ident.fit.sigma < 3 * TAU_NOISE)  # the residual is the (filtered) sensor noise, not model error
    val = idn.FourierTrajectory.random([0.0, 0.0], RANGE, QD_MAX, harmonics=5, period_s=5.0, seed=7)
    Qv, TAUv, _ = simulate(model, val, 5.0, seed=1)
    err, rms = idn.prediction_error(ident, model, DT, Qv, TAUv)
    assert np.all(err < PREDICTION_REL_TOL * rms)


def _write_joint_state_bag(path: Path, names: list[str], q: np.ndarray, effort: np.ndarray) -> None:
    store = bagio.typestore()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=store)
    for k in range(q.shape[0]):
        ns = k * 1_000_000
        msg = JointState(header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""), name=names,
                         position=q[k], velocity=np.zeros(2), effort=effort[k])
        writer.write(conn, 1_700_000_000_000_000_000 + ns, store.serialize_cdr(msg, msg.__msgtype__))
    writer.close()


def test_rc2_identify_prints_the_table_from_a_bag(model: RobotModel, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """``rc2 identify BAG --robot planar_2r --friction``: the bag holds the simulator's convention (effort of
    state k+1 = torque of step k); the table shows every base parameter with its URDF value, Fv ≈ 0.1."""
    traj = idn.FourierTrajectory.random([0.0, 0.0], RANGE, QD_MAX, harmonics=5, period_s=5.0, seed=1, model=model)
    Q, TAU, _ = simulate(model, traj, 6.0, seed=2, friction=0.1)
    effort = np.vstack([np.zeros((1, 2)), TAU[:-1]])  # state 0 reports zero effort
    _write_joint_state_bag(tmp_path / "ident", model.joint_names, Q, effort)
    assert identify_cli.main([str(tmp_path / "ident"), "--robot", "planar_2r", "--friction"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith(("Fv", "mc", "m2", "Iyy"))}
    base = base_parameters(model)
    true = base.values(model.parameters())
    for name, value in zip(base.names, true):
        key = name
        assert float(rows[key][3]) == pytest.approx(value, abs=1e-4)  # the URDF column
        assert float(rows[key][1]) == pytest.approx(value, abs=5 * PARAM_TOL)  # 6 s of data, not 10 s
    for j in (1, 2):
        assert float(rows[f"Fv{j}"][1]) == pytest.approx(0.1, abs=0.01)
    assert "condition number" in out
    assert identify_cli.main([str(tmp_path / "missing"), "--robot", "planar_2r"]) == 2
