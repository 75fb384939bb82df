"""RobotModel against Pinocchio identities, finite differences and closed forms from the course.

Oracles:
- identities on seeded random states for every fixed-base robot of config/robots (002 eqs. (31),
  (35)-(36), (38), (44), (52), section 5.3.1 and 5.9): C qd = rnea(q, qd, 0) - g, Mdot - 2C skew with
  Mdot from central differences of M, C equal to the Christoffel-symbol matrix built from dM/dq,
  M symmetric positive definite, regressor @ parameters = inverse dynamics, forward dynamics inverts
  inverse dynamics, T = 1/2 qd^T M qd, g = dU/dq, Jacobians against finite differences of fk;
- closed forms: the 2R arm of 001 eqs. (7), (14), (15), the RP arm derived by hand, the pendulum,
  and the SCARA of 003 Problem 7.3.
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control.model import PARAMS_PER_BODY, RobotModel
from rc2_core.robots import available_robots, load_robot_spec

FIXED_BASE = [r for r in available_robots() if load_robot_spec(r).base == "fixed"]
N_STATES = 5  # random states per robot and identity: enough to catch a wrong term, cheap
SEED = 20261214

# Tolerances. Pinocchio's algorithms are exact up to round-off: entries are O(1..100) and a few hundred
# flops deep, so 1e-9 leaves three orders of magnitude of margin over double round-off (~1e-13).
EXACT_TOL = 1e-9
# Central differences with step H: truncation error ~ H^2 * |third derivative| ~ 1e-10, round-off
# ~ eps * |M| / H ~ 1e-10 * |M| (|M| up to ~500 for the SCARA) -> 1e-6 relative to the largest entry.
FD_STEP = 1e-6
FD_REL_TOL = 1e-6
G0 = 9.81  # gravity [m/s^2] of every URDF (world -z), the g0 of 001 and 002


def random_state(model: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q uniform inside the joint limits (continuous joints in [-pi, pi]), qd and qdd standard normal."""
    lo = np.where(np.isfinite(model.lower_limit), model.lower_limit, -np.pi)
    hi = np.where(np.isfinite(model.upper_limit), model.upper_limit, np.pi)
    return rng.uniform(lo, hi), rng.normal(size=model.nv), rng.normal(size=model.nv)


def states(robot: str) -> tuple[RobotModel, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    model = RobotModel.from_robot(robot)
    rng = np.random.default_rng(SEED)
    return model, [random_state(model, rng) for _ in range(N_STATES)]


def fd_inertia_derivatives(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """dM/dq by central differences: (n, n, n) array, last index = the coordinate differentiated."""
    n = model.nv
    dM = np.zeros((n, n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = FD_STEP
        dM[:, :, k] = (model.inertia(q + e) - model.inertia(q - e)) / (2 * FD_STEP)
    return dM


def assert_close(actual: np.ndarray, expected: np.ndarray, tol: float, what: str) -> None:
    err = float(np.max(np.abs(np.asarray(actual) - np.asarray(expected)))) if np.size(expected) else 0.0
    assert err <= tol, f"{what}: max error {err:.3e} > {tol:.1e}"


# --------------------------------------------------------------------------- identities (every robot)
@pytest.mark.parametrize("robot", FIXED_BASE)
def test_inertia_symmetric_positive_definite(robot: str) -> None:
    """002 section 5.3.1: M(q) symmetric, positive definite."""
    model, samples = states(robot)
    for q, _, _ in samples:
        M = model.inertia(q)
        assert M.shape == (model.nv, model.nv)
        assert_close(M, M.T, EXACT_TOL, f"{robot}: M - M^T")
        assert np.min(np.linalg.eigvalsh(M)) > 0.0, f"{robot}: M not positive definite at q={q}"


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_coriolis_times_qd_is_rnea_without_gravity(robot: str) -> None:
    """C(q, qd) qd = rnea(q, qd, 0) - g(q) and nle = C qd + g (002 eq. (31))."""
    model, samples = states(robot)
    zero = np.zeros(model.nv)
    for q, qd, _ in samples:
        g = model.gravity(q)
        assert_close(g, model.inverse_dynamics(q, zero, zero), EXACT_TOL, f"{robot}: g = rnea(q, 0, 0)")
        assert_close(model.coriolis(q, qd) @ qd, model.inverse_dynamics(q, qd, zero) - g, EXACT_TOL,
                     f"{robot}: C qd")
        assert_close(model.nle(q, qd), model.coriolis(q, qd) @ qd + g, EXACT_TOL, f"{robot}: nle")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_inverse_dynamics_is_m_qdd_plus_c_qd_plus_g(robot: str) -> None:
    """tau = M qdd + C qd + g (002 eq. (31)): the three terms assembled by hand equal RNEA."""
    model, samples = states(robot)
    for q, qd, qdd in samples:
        expected = model.inertia(q) @ qdd + model.coriolis(q, qd) @ qd + model.gravity(q)
        assert_close(model.inverse_dynamics(q, qd, qdd), expected, EXACT_TOL, f"{robot}: rnea")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_mdot_minus_2c_is_skew(robot: str) -> None:
    """Mdot - 2C skew-symmetric (002 section 5.9), Mdot = sum_k dM/dq_k qd_k from central differences."""
    model, samples = states(robot)
    for q, qd, _ in samples:
        Mdot = fd_inertia_derivatives(model, q) @ qd
        N = Mdot - 2 * model.coriolis(q, qd)
        scale = max(1.0, float(np.max(np.abs(Mdot))))
        assert_close(N + N.T, np.zeros_like(N), FD_REL_TOL * scale, f"{robot}: (Mdot - 2C) + its transpose")
        assert_close(model.inertia_dot(q, qd), Mdot, FD_REL_TOL * scale, f"{robot}: inertia_dot")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_coriolis_is_the_christoffel_matrix(robot: str) -> None:
    """C_ij = sum_k c_ijk qd_k, c_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) (002 eqs. (35)-(36))."""
    model, samples = states(robot)
    for q, qd, _ in samples:
        dM = fd_inertia_derivatives(model, q)
        c = 0.5 * (dM + dM.transpose(0, 2, 1) - dM.transpose(2, 1, 0))  # c[i, j, k]
        C = c @ qd
        scale = max(1.0, float(np.max(np.abs(dM))))
        assert_close(model.coriolis(q, qd), C, FD_REL_TOL * scale * max(1.0, float(np.max(np.abs(qd)))),
                     f"{robot}: C vs Christoffel")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_regressor_times_parameters_is_inverse_dynamics(robot: str) -> None:
    """Y(q, qd, qdd) pi = tau (002 eq. (52)); 10 parameters per body."""
    model, samples = states(robot)
    pi = model.parameters()
    assert pi.shape == (PARAMS_PER_BODY * len(model.link_masses()),)
    assert_close(pi[0::PARAMS_PER_BODY], model.link_masses(), EXACT_TOL, f"{robot}: masses in pi")
    for q, qd, qdd in samples:
        Y = model.regressor(q, qd, qdd)
        assert Y.shape == (model.nv, pi.size)
        assert_close(Y @ pi, model.inverse_dynamics(q, qd, qdd), EXACT_TOL, f"{robot}: Y pi")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_forward_dynamics_inverts_inverse_dynamics(robot: str) -> None:
    """aba(q, qd, rnea(q, qd, qdd)) = qdd."""
    model, samples = states(robot)
    for q, qd, qdd in samples:
        tau = model.inverse_dynamics(q, qd, qdd)
        assert_close(model.forward_dynamics(q, qd, tau), qdd, EXACT_TOL, f"{robot}: aba(rnea)")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_energy_and_momentum(robot: str) -> None:
    """T = 1/2 qd^T M qd (002 eq. (38)), p = M qd (002 eq. (175)), g = dU/dq (002 eq. (44))."""
    model, samples = states(robot)
    for q, qd, _ in samples:
        M = model.inertia(q)
        assert abs(model.kinetic_energy(q, qd) - 0.5 * qd @ M @ qd) <= EXACT_TOL
        assert_close(model.momentum(q, qd), M @ qd, EXACT_TOL, f"{robot}: momentum")
        dU = np.zeros(model.nv)
        for k in range(model.nv):
            e = np.zeros(model.nv)
            e[k] = FD_STEP
            dU[k] = (model.potential_energy(q + e) - model.potential_energy(q - e)) / (2 * FD_STEP)
        scale = max(1.0, float(np.max(np.abs(dU))))
        assert_close(model.gravity(q), dU, FD_REL_TOL * scale * 10, f"{robot}: g = dU/dq")


@pytest.mark.parametrize("robot", FIXED_BASE)
def test_jacobian_against_finite_differences(robot: str) -> None:
    """Linear rows: d p_ee / dq; angular rows: omega from dR R^T; jacobian_dot_qd = d(J qd)/dt at qdd = 0."""
    model, samples = states(robot)
    n = model.nv
    for q, qd, _ in samples:
        J = model.jacobian(q)
        assert J.shape == (6, n)
        R = model.fk(q)[:3, :3]
        for k in range(n):
            e = np.zeros(n)
            e[k] = FD_STEP
            Tp, Tm = model.fk(q + e), model.fk(q - e)
            assert_close(J[:3, k], (Tp[:3, 3] - Tm[:3, 3]) / (2 * FD_STEP), FD_REL_TOL * 10, f"{robot}: Jv col {k}")
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * FD_STEP) @ R.T  # skew(omega_k)
            assert_close(J[3:, k], np.array([W[2, 1], W[0, 2], W[1, 0]]), FD_REL_TOL * 10, f"{robot}: Jw col {k}")
        # d/dt (J(q(t)) qd) along q(t) = q + t qd with qdd = 0
        Jdot_qd = (model.jacobian(q + FD_STEP * qd) - model.jacobian(q - FD_STEP * qd)) @ qd / (2 * FD_STEP)
        scale = max(1.0, float(np.max(np.abs(Jdot_qd))))
        assert_close(model.jacobian_dot_qd(q, qd), Jdot_qd, FD_REL_TOL * 10 * scale, f"{robot}: Jdot qd")


# --------------------------------------------------------------------------- closed forms
# 001_2ecc37e68e51603c.txt Task 1: L1 = 1.0, L2 = 0.6, m1 = m2 = 1 kg, rc = L/2, Izz = m L^2 / 12.
L1, L2, M1, M2 = 1.0, 0.6, 1.0, 1.0
RC1, RC2 = L1 / 2, L2 / 2
IZZ1, IZZ2 = M1 * L1**2 / 12, M2 * L2**2 / 12


def inertia_2r(q: np.ndarray) -> np.ndarray:
    """001 eq. (7) (A = M)."""
    c2 = np.cos(q[1])
    a11 = M2 * L1**2 + 2 * M2 * L1 * RC2 * c2 + M1 * RC1**2 + M2 * RC2**2 + IZZ1 + IZZ2
    a12 = M2 * RC2**2 + L1 * M2 * RC2 * c2 + IZZ2
    a22 = M2 * RC2**2 + IZZ2
    return np.array([[a11, a12], [a12, a22]])


def coriolis_vector_2r(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """001 eq. (14): b(q, qd) = C(q, qd) qd."""
    s2 = np.sin(q[1])
    return np.array([-L1 * M2 * qd[1] * RC2 * s2 * (2 * qd[0] + qd[1]), L1 * M2 * qd[0] ** 2 * RC2 * s2])


def gravity_2r(q: np.ndarray) -> np.ndarray:
    """001 eq. (15), gravity 'downwards on y' of the plane = world -z here (course (x, y) = world (x, z))."""
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([G0 * M2 * (RC2 * c12 + L1 * c1) + G0 * M1 * RC1 * c1, G0 * M2 * RC2 * c12])


def test_planar_2r_matches_001_closed_form() -> None:
    """planar_2r: M = 001 eq. (7), C qd = 001 eq. (14), g = 001 eq. (15).

    The tip is at (L1 c1 + L2 c12, L1 s1 + L2 s12) of the course plane = world (x, z).
    """
    model = RobotModel.from_robot("planar_2r")
    rng = np.random.default_rng(SEED)
    for _ in range(N_STATES):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2), rng.normal(size=2)
        assert_close(model.inertia(q), inertia_2r(q), EXACT_TOL, "M vs 001 eq. (7)")
        assert_close(model.coriolis(q, qd) @ qd, coriolis_vector_2r(q, qd), EXACT_TOL, "C qd vs 001 eq. (14)")
        assert_close(model.gravity(q), gravity_2r(q), EXACT_TOL, "g vs 001 eq. (15)")
        tau = inertia_2r(q) @ qdd + coriolis_vector_2r(q, qd) + gravity_2r(q)  # 001 eq. (3)
        assert_close(model.inverse_dynamics(q, qd, qdd), tau, EXACT_TOL, "tau vs 001 eq. (3)")
        p = model.fk(q)[:3, 3]
        expected = [L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1]), 0.0, L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1])]
        assert_close(p, np.array(expected), EXACT_TOL, "tip position (course (x, y) = world (x, z))")


# rp_planar parameters (config/robots/rp_planar.urdf): link 1 mass 2 kg with CoM on the joint-1 axis,
# Ic1 = 0.5; link 2 m2 = 1.5 kg, Ic2 = 0.1, CoM dc2 = 0.2 m behind the tip; tip at distance q2.
RP_IC1, RP_M2, RP_IC2, RP_DC2 = 0.5, 1.5, 0.1, 0.2


def rp_closed_form(q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hand-derived dynamics of the RP arm (returns M, C qd, g).

    Derivation (Lagrange, 002 section 5.2). Link 1 only rotates about its CoM: T1 = 1/2 Ic1 qd1^2, U1 = 0.
    Link 2's CoM lies on the link at r = q2 - dc2 from the joint-1 axis: p_c2 = r (c1, s1) in the plane,
    so |v_c2|^2 = qd2^2 + r^2 qd1^2 and its angular velocity is qd1:
        T = 1/2 (Ic1 + Ic2 + m2 r^2) qd1^2 + 1/2 m2 qd2^2
        => M = diag(Ic1 + Ic2 + m2 (q2 - dc2)^2, m2).
    Christoffel symbols (002 eq. (36)) with dM11/dq2 = 2 m2 r the only non-zero derivative:
        c112 = c121 = m2 r, c211 = -m2 r   => C qd = (2 m2 r qd1 qd2, -m2 r qd1^2).
    Gravity g0 along the plane's -y: U = m2 g0 r s1 => g = (m2 g0 r c1, m2 g0 s1).
    """
    r = q[1] - RP_DC2
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    M = np.diag([RP_IC1 + RP_IC2 + RP_M2 * r**2, RP_M2])
    c = np.array([2 * RP_M2 * r * qd[0] * qd[1], -RP_M2 * r * qd[0] ** 2])
    g = np.array([RP_M2 * G0 * r * c1, RP_M2 * G0 * s1])
    return M, c, g


def test_rp_planar_matches_hand_derivation() -> None:
    """rp_planar: M, C qd, g against :func:`rp_closed_form`; the tip is at q2 (c1, s1)."""
    model = RobotModel.from_robot("rp_planar")
    rng = np.random.default_rng(SEED)
    for _ in range(N_STATES):
        q = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 1.5)])
        qd = rng.normal(size=2)
        M, c, g = rp_closed_form(q, qd)
        assert_close(model.inertia(q), M, EXACT_TOL, "RP M")
        assert_close(model.coriolis(q, qd) @ qd, c, EXACT_TOL, "RP C qd")
        assert_close(model.gravity(q), g, EXACT_TOL, "RP g")
        assert_close(model.fk(q)[:3, 3], np.array([q[1] * np.cos(q[0]), 0.0, q[1] * np.sin(q[0])]), EXACT_TOL,
                     "RP tip")


def test_pendulum_gravity_and_inertia() -> None:
    """Pendulum (rod l = 2 m, m = 10 kg, q = 0 hanging): g(q) = m g0 l/2 sin q, M = m l^2 / 3."""
    model = RobotModel.from_robot("pendulum")
    m, length = 10.0, 2.0
    for q in np.linspace(-np.pi, np.pi, 9):
        assert_close(model.gravity([q]), np.array([m * G0 * length / 2 * np.sin(q)]), EXACT_TOL, "pendulum g")
        assert_close(model.inertia([q]), np.array([[m * length**2 / 3]]), EXACT_TOL, "pendulum M")
    assert model.effort_limit[0] == 200.0


# SCARA parameters (config/robots/scara.urdf header): a1 = a2 = 1 m, links 1-2 50 kg with CoM at mid-link and
# 10 kg m^2 about the CoM, quill m3 = 10 kg (Izz 0.05), wrist m4 = 2 kg (Izz 0.01), CoMs of 3, 4 on the quill axis.
SC_A1 = SC_A2 = 1.0
SC_L = 0.5
SC_M12, SC_I12 = 50.0, 10.0
SC_M3, SC_I3, SC_M4, SC_I4 = 10.0, 0.05, 2.0, 0.01


def test_scara_matches_003_problem_7_3_structure() -> None:
    """SCARA (003 Problem 7.3): planar-arm inertia + load m3 + m4 at a2, g = (0, 0, (m3 + m4) g0, 0),
    C with k = -(m2 l2 + (m3 + m4) a2) a1 s2: C = [[k qd2, k (qd1 + qd2), 0, 0], [-k qd1, 0, 0, 0], 0, 0].
    """
    model = RobotModel.from_robot("scara")
    rng = np.random.default_rng(SEED)
    mload = SC_M3 + SC_M4
    for _ in range(N_STATES):
        q, qd, _ = random_state(model, rng)
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        b11 = (SC_I12 + SC_M12 * SC_L**2 + SC_I12 + SC_M12 * (SC_A1**2 + SC_L**2 + 2 * SC_A1 * SC_L * c2)
               + SC_I3 + SC_I4 + mload * (SC_A1**2 + SC_A2**2 + 2 * SC_A1 * SC_A2 * c2))
        b12 = SC_I12 + SC_M12 * (SC_L**2 + SC_A1 * SC_L * c2) + SC_I3 + SC_I4 + mload * (SC_A2**2 + SC_A1 * SC_A2 * c2)
        b22 = SC_I12 + SC_M12 * SC_L**2 + SC_I3 + SC_I4 + mload * SC_A2**2
        M = np.array([[b11, b12, 0, SC_I4], [b12, b22, 0, SC_I4], [0, 0, mload, 0], [SC_I4, SC_I4, 0, SC_I4]])
        assert_close(model.inertia(q), M, EXACT_TOL, "SCARA M")
        assert_close(model.gravity(q), np.array([0.0, 0.0, mload * G0, 0.0]), EXACT_TOL, "SCARA g (003: g3 = m3 g)")
        k = -(SC_M12 * SC_L + mload * SC_A2) * SC_A1 * s2
        C = np.zeros((4, 4))
        C[0, 0], C[0, 1], C[1, 0] = k * qd[1], k * (qd[0] + qd[1]), -k * qd[0]
        assert_close(model.coriolis(q, qd), C, EXACT_TOL, "SCARA C (003: c112 = c122 = -c211 = k)")
        x = SC_A1 * np.cos(q[0]) + SC_A2 * np.cos(q[0] + q[1])
        y = SC_A1 * np.sin(q[0]) + SC_A2 * np.sin(q[0] + q[1])
        T = model.fk(q, "tool")
        assert_close(T[:3, 3], np.array([x, y, 1.0 - 0.4 + q[2] - 0.1]), EXACT_TOL, "SCARA tool position")
        yaw = q[0] + q[1] + q[3]
        assert_close(T[:3, 2], np.array([0.0, 0.0, -1.0]), EXACT_TOL, "SCARA tool z axis points down")
        assert_close(T[:3, 0], np.array([np.cos(yaw), np.sin(yaw), 0.0]), EXACT_TOL, "SCARA tool yaw")


# --------------------------------------------------------------------------- altered models
def test_with_payload_adds_a_point_mass_at_the_tip() -> None:
    """2R with payload mp at the tip == 001's model with link 2 of mass m2 + mp, CoM moved, inertia shifted."""
    mp = 0.7
    base = RobotModel.from_robot("planar_2r")
    loaded = base.with_payload(mp)
    rng = np.random.default_rng(SEED)
    for _ in range(N_STATES):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2)
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        extra_g = mp * G0 * np.array([L1 * c1 + L2 * c12, L2 * c12])
        assert_close(loaded.gravity(q), base.gravity(q) + extra_g, EXACT_TOL, "payload gravity")
        Jtip = base.jacobian(q)[:3]
        assert_close(loaded.inertia(q), base.inertia(q) + mp * Jtip.T @ Jtip, EXACT_TOL, "payload inertia")
        # the point mass needs the force mp (a_tip - g0) at the tip: tau_extra = mp Jv^T (Jv qdd + Jvdot qd - g0)
        qdd = rng.normal(size=2)
        a_tip = Jtip @ qdd + base.jacobian_dot_qd(q, qd)[:3]
        expected = base.inverse_dynamics(q, qd, qdd) + mp * Jtip.T @ (a_tip - np.array([0.0, 0.0, -G0]))
        assert_close(loaded.inverse_dynamics(q, qd, qdd), expected, EXACT_TOL, "payload inverse dynamics")
    q0 = np.zeros(2)
    assert_close(base.gravity(q0), gravity_2r(q0), EXACT_TOL, "the original model is unchanged")
    # com offset in the tip frame: 0.1 m further along the link = a tip 0.1 m longer for the payload
    off = base.with_payload(mp, "tip", com=(0.1, 0.0, 0.0))
    assert_close(off.gravity(q0) - base.gravity(q0), mp * G0 * np.array([L1 + L2 + 0.1, L2 + 0.1]), EXACT_TOL,
                 "payload com offset")


def test_with_mass_scale_scalar_and_per_link() -> None:
    """Scaling every body by s scales M and g by s; per-link scaling equals 001's formulas with m_i, I_i scaled."""
    base = RobotModel.from_robot("planar_2r")
    q, qd = np.array([0.4, -1.1]), np.array([0.3, 0.8])
    s = base.with_mass_scale(1.5)
    assert_close(s.inertia(q), 1.5 * base.inertia(q), EXACT_TOL, "scaled M")
    assert_close(s.gravity(q), 1.5 * base.gravity(q), EXACT_TOL, "scaled g")
    # 001 gravity compensation with m2 under-estimated as 0.995 (001 Task 1.3)
    w = base.with_mass_scale([1.0, 0.995])
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    expected = np.array([G0 * 0.995 * (RC2 * c12 + L1 * c1) + G0 * M1 * RC1 * c1, G0 * 0.995 * RC2 * c12])
    assert_close(w.gravity(q), expected, EXACT_TOL, "per-link scaled g")
    assert_close(w.link_masses(), np.array([1.0, 0.995]), EXACT_TOL, "per-link masses")
    assert_close(base.link_masses(), np.array([1.0, 1.0]), EXACT_TOL, "original masses unchanged")
    assert_close(w.coriolis(q, qd) @ qd, w.inverse_dynamics(q, qd, np.zeros(2)) - w.gravity(q), EXACT_TOL,
                 "scaled model stays consistent")


def test_with_gravity() -> None:
    model = RobotModel.from_robot("pendulum").with_gravity((0.0, 0.0, -1.62))
    assert_close(model.gravity([0.5]), np.array([10.0 * 1.62 * 1.0 * np.sin(0.5)]), EXACT_TOL, "lunar gravity")
    assert_close(model.gravity_vector, np.array([0.0, 0.0, -1.62]), 0.0, "gravity vector")


# --------------------------------------------------------------------------- attributes and errors
def test_attributes_and_frames() -> None:
    model = RobotModel.from_robot("planar_2r")
    assert (model.nq, model.nv) == (2, 2)
    assert model.joint_names == ["joint1", "joint2"]
    assert model.ee_frame == "tip" and "link2" in model.frame_names
    assert_close(model.effort_limit, np.array([100.0, 100.0]), 0.0, "effort limits")
    assert_close(model.velocity_limit, np.array([10.0, 10.0]), 0.0, "velocity limits")
    assert_close(model.upper_limit, np.array([2 * np.pi, 2 * np.pi]), 1e-12, "upper limits")
    # frame by name: the joint-2 frame sits at the end of link 1
    assert_close(model.fk([0.0, 0.0], "link2")[:3, 3], np.array([L1, 0.0, 0.0]), EXACT_TOL, "link2 frame")
    same = RobotModel(model.urdf_path)
    assert same.name == "planar_2r" and same.ee_frame == "tip"


def test_continuous_joints_are_plain_angles() -> None:
    """diffdrive wheels (URDF continuous joints): q is an angle, fk periodic in 2 pi, J = dfk/dq."""
    model = RobotModel.from_robot("diffdrive")
    assert model.nq == model.nv == 2
    assert np.all(np.isinf(model.lower_limit)) and np.all(np.isinf(model.upper_limit))
    T0, T1 = model.fk([0.3, 0.0], "left_wheel"), model.fk([0.3 + 2 * np.pi, 0.0], "left_wheel")
    assert_close(T0, T1, EXACT_TOL, "fk periodic")
    assert_close(model.fk([0.3, 0.0], "left_wheel")[:3, 3], np.array([0.0, 0.15, 0.0]), EXACT_TOL, "wheel position")
    assert_close(model.jacobian([0.3, -0.2], "left_wheel")[3:], np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]),
                 EXACT_TOL, "wheel spin axis +y")


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda m: m.inertia([0.0, 0.0, 0.0]), "q: expected shape (2,)"),
        (lambda m: m.coriolis([0.0, 0.0], [1.0]), "qd: expected shape (2,)"),
        (lambda m: m.inverse_dynamics([0.0, 0.0], [0.0, 0.0], [[1.0, 2.0]]), "qdd: expected shape (2,)"),
        (lambda m: m.forward_dynamics([0.0, 0.0], [0.0, 0.0], [np.nan, 0.0]), "tau: not finite"),
        (lambda m: m.fk([0.0, 0.0], "nope"), "unknown frame 'nope'"),
        (lambda m: m.jacobian([0.0, 0.0], "wrist"), "frames: universe"),
        (lambda m: m.with_payload(-1.0), "payload mass"),
        (lambda m: m.with_payload(1.0, com=(0.0, 0.0)), "com: expected shape (3,)"),
        (lambda m: m.with_mass_scale([1.0, 2.0, 3.0]), "scale: expected shape (2,)"),
        (lambda m: m.with_mass_scale(0.0), "mass scale must be finite and > 0"),
    ],
)
def test_helpful_value_errors(call, message: str) -> None:  # type: ignore[no-untyped-def]
    model = RobotModel.from_robot("planar_2r")
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        call(model)


def test_unknown_robot_and_missing_urdf() -> None:
    with pytest.raises(ValueError, match="unknown robot 'nosuch'"):
        RobotModel.from_robot("nosuch")
    with pytest.raises(ValueError, match="URDF file not found"):
        RobotModel("/nonexistent/robot.urdf")
