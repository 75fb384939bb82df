"""Dynamic-model extras (rc2_control.dynamics_extras): body inertias against numerical integration, the
moving-frames kinetic energy against RobotModel, static balancing against Pinocchio's gravity, the S′ / S″
factorisations against finite differences of M, and the 2R arm's base parameters against 003 (S7.2).

References: 002 eqs. (33)-(34), (37)-(44), §5.5.1, §5.6.1, §5.9.2, §6.1; 003 (S7.2).
"""

from __future__ import annotations

import numpy as np
import pytest

from rc2_control import dynamics_extras as dx
from rc2_control.kinematics import planar_dh
from rc2_control.model import RobotModel

EXACT = 1e-9  # identities of a few dozen flops on O(1) numbers: round-off ~1e-14, margin 1e5
GRID_REL = 2e-3  # midpoint rule on an 80^3 grid: relative error ~ (1/80)^2 / 12 * a few ~ 1e-4, margin 10
FD_STEP = 1e-6  # central differences of M: error ~ h² |M'''| + eps |M| / h ~ 1e-10
FD_TOL = 1e-6
G0 = 9.81


def _grid_inertia(inside: object, half: tuple[float, float, float], n: int = 80) -> np.ndarray:
    """Inertia tensor of a unit-mass homogeneous body {inside(x, y, z)} by the midpoint rule on a grid."""
    axes = [(np.arange(n) + 0.5) / n * 2 * h - h for h in half]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    mask = inside(X, Y, Z)  # type: ignore[operator]
    x, y, z = X[mask], Y[mask], Z[mask]
    r = np.stack([x, y, z])
    I = np.eye(3) * np.sum(x**2 + y**2 + z**2) - r @ r.T
    return I / mask.sum()


def test_box_inertia_eq_33_against_numerical_integration() -> None:
    a, b, c = 0.3, 0.5, 0.2
    num = _grid_inertia(lambda X, Y, Z: np.ones_like(X, dtype=bool), (a / 2, b / 2, c / 2))
    assert np.allclose(dx.box_inertia(1.0, a, b, c), num, rtol=GRID_REL, atol=GRID_REL * num.max())
    # thin-rod limit: m L² / 12 about the transverse axes, the planar_2r URDF's iyy for L1 = 1 m
    assert dx.box_inertia(1.0, 1.0, 0.0, 0.0)[1, 1] == pytest.approx(1.0 / 12.0, rel=EXACT)


def test_hollow_cylinder_inertia_eq_34_against_numerical_integration() -> None:
    a, b, c = 0.1, 0.25, 0.4  # inner radius, outer radius, height (axis x)
    num = _grid_inertia(lambda X, Y, Z: (Y**2 + Z**2 <= b**2) & (Y**2 + Z**2 >= a**2), (c / 2, b, b), n=120)
    assert np.allclose(dx.hollow_cylinder_inertia(1.0, a, b, c), num, rtol=GRID_REL * 3, atol=GRID_REL * num.max())
    assert dx.hollow_cylinder_inertia(2.0, 0.0, 0.3, 1.0)[0, 0] == pytest.approx(2.0 * 0.3**2 / 2, rel=EXACT)


def _planar_links(model: RobotModel, lengths: list[float]) -> list[dx.LinkInertia]:
    """The URDF links in DH frames: frame i sits at the end of link i, x along the link, z the joint axis
    (out of the course plane = URDF −y). CoM at −(L_i − c_i) on x; inertia: x ↔ URDF x, y ↔ URDF z, z ↔ URDF y."""
    links = []
    params = model.parameters().reshape(-1, 10)
    for i, L in enumerate(lengths):
        m, cx = params[i, 0], params[i, 1] / params[i, 0]
        ixx, iyy, izz = params[i, 4], params[i, 6], params[i, 9]  # about the joint-frame origin
        # back to the CoM (parallel axes along x): I_c = I_o − m (|c|² I − c cᵀ)
        Ic = np.diag([ixx, iyy - m * cx**2, izz - m * cx**2])
        links.append(dx.LinkInertia(m, (cx - L, 0.0, 0.0), tuple(map(tuple, Ic[[0, 2, 1]][:, [0, 2, 1]]))))
    return links


@pytest.mark.parametrize(("robot", "lengths"), [("planar_2r", [1.0, 0.6]), ("planar_3r", [0.5, 0.5, 0.5])])
def test_moving_frames_kinetic_energy_equals_the_model(robot: str, lengths: list[float]) -> None:
    """002 §5.5.1 on the DH table of the planar arm equals ½ q̇ᵀ M(q) q̇ of Pinocchio (002 eq. (38))."""
    model = RobotModel.from_robot(robot)
    links = _planar_links(model, lengths)
    dh = planar_dh(lengths)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, model.nv), rng.normal(size=model.nv)
        T, parts = dx.moving_frames_kinetic_energy(dh, links, q, qd)
        assert T == pytest.approx(model.kinetic_energy(q, qd), rel=EXACT, abs=EXACT)
        assert T == pytest.approx(0.5 * qd @ model.inertia(q) @ qd, rel=EXACT, abs=EXACT)
        assert all(p >= 0 for p in parts)


def test_moving_frames_prismatic_joint() -> None:
    """An RP arm in DH form (joint 2 slides along the rotating link): T = ½ m2 (ḋ² + d² θ̇²) + ½ I1 θ̇² for a
    point-mass slider at the frame origin (the classical polar-coordinates closed form)."""
    from rc2_control.kinematics import DHTable

    dh = DHTable(a=(0.0, 0.0), alpha=(np.pi / 2, 0.0), d=(0.0, 0.0), theta=(np.pi / 2, 0.0), joint_types="RP")
    I1, m2 = 0.2, 1.5
    links = [dx.LinkInertia(0.0, (0.0, 0.0, 0.0), ((I1, 0, 0), (0, I1, 0), (0, 0, I1))),
             dx.LinkInertia(m2, (0.0, 0.0, 0.0), ((0.0, 0, 0), (0, 0.0, 0), (0, 0, 0.0)))]
    q, qd = np.array([0.4, 0.7]), np.array([1.3, -0.5])
    T, _ = dx.moving_frames_kinetic_energy(dh, links, q, qd)
    assert T == pytest.approx(0.5 * m2 * (qd[1] ** 2 + q[1] ** 2 * qd[0] ** 2) + 0.5 * I1 * qd[0] ** 2, rel=EXACT)


def test_planar_gravity_closed_form_matches_the_model() -> None:
    """g_j = g0 Σ_{k>=j} a_k cos θ_k (002 eq. (44)) equals Pinocchio's g(q) on planar_3r."""
    model = RobotModel.from_robot("planar_3r")
    a = dx.planar_gravity_coefficients([0.5] * 3, [1.0] * 3, [0.25] * 3)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-3, 3, 3)
        assert np.allclose(dx.planar_gravity(q, a, G0), model.gravity(q), atol=EXACT)


def test_static_balancing_conditions_zero_the_gravity_term() -> None:
    """002 §5.6.1: with the CoMs of :func:`balancing_com_offsets` Pinocchio's g(q) vanishes for every q, and
    with any one CoM moved it does not."""
    model = RobotModel.from_robot("planar_3r")
    L, m = [0.5] * 3, [1.0, 1.0, 1.0]
    d = dx.balancing_com_offsets(L, m)
    assert np.allclose(d, [-1.0, -0.5, 0.0])  # -L Σ_{i>k} m_i / m_k
    balanced = model
    for i in range(3):
        balanced = balanced.with_body_inertia(i, m[i], (d[i], 0.0, 0.0), np.diag([1e-6, 0.02, 0.02]))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-3, 3, 3)
        assert np.allclose(balanced.gravity(q), 0.0, atol=EXACT)
    off = balanced.with_body_inertia(1, 1.0, (d[1] + 0.1, 0.0, 0.0), np.diag([1e-6, 0.02, 0.02]))
    assert np.abs(off.gravity(np.array([0.0, 0.0, 0.0]))).max() > 0.5  # 0.1 kg m x g0 ~ 1 N m


def _mdot_fd(model: RobotModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return (model.inertia(q + FD_STEP * qd) - model.inertia(q - FD_STEP * qd)) / (2 * FD_STEP)


def test_non_standard_factorisations_s_prime_and_s_second() -> None:
    """002 §5.9.2 on planar_3r: S′ q̇ = S″ q̇ = c; Ṁ − 2S′ skew (Ṁ by finite differences), Ṁ − 2S″ not."""
    model = RobotModel.from_robot("planar_3r")
    rng = np.random.default_rng(9)
    for _ in range(4):
        q, qd = rng.uniform(-3, 3, 3), rng.normal(size=3)
        c = model.nle(q, qd) - model.gravity(q)
        Md = _mdot_fd(model, q, qd)
        S1 = dx.skew_preserving_factorisation(model, q, qd, alpha=0.7)
        S2 = dx.non_skew_factorisation(model, q, qd, alpha=0.7)
        S = model.coriolis(q, qd)
        for Sx in (S1, S2):
            assert np.allclose(Sx @ qd, c, atol=EXACT)
            assert np.abs(Sx - S).max() > 0.1  # really a different factorisation
        N1, N2 = Md - 2 * S1, Md - 2 * S2
        assert np.allclose(N1 + N1.T, 0.0, atol=FD_TOL)
        assert np.abs(N2 + N2.T).max() > 0.1
    with pytest.raises(ValueError, match="n >= 3"):
        dx.skew_preserving_factorisation(RobotModel.from_robot("planar_2r"), np.zeros(2), np.ones(2))


def _s72_regressor(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, a1: float) -> np.ndarray:
    """The planar 2R regressor in the four parameters of 003 (S7.2) without motors (CoMs on the link axes):
    π1 = m1 c1 + a1 m2 (first moment about joint 1), π2 = I1 about joint 1 + a1² m2, π3 = m2 c2 (first moment
    of link 2), π4 = I2 about joint 2. The seed's text is garbled; derived again from 002 eq. (31)."""
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    Y = np.zeros((2, 4))
    Y[0] = [G0 * c1, qdd[0], a1 * (c2 * (2 * qdd[0] + qdd[1]) - s2 * (qd[1] ** 2 + 2 * qd[0] * qd[1])) + G0 * c12,
            qdd[0] + qdd[1]]
    Y[1] = [0.0, 0.0, a1 * (c2 * qdd[0] + s2 * qd[0] ** 2) + G0 * c12, qdd[0] + qdd[1]]
    return Y


def test_base_parameters_of_the_2r_arm_against_the_manual() -> None:
    """002 §6.1 / 003 (S7.2): the 2R arm's minimum is 5 with the second motor's inertia I_m2; without motors
    (the URDF) and with CoMs on the link axes it is 4, and the 4-column closed-form regressor reproduces the
    model's torque exactly. The full 20-parameter regressor has rank 6: the two off-axis first moments
    m1 c1z, m2 c2z add one independent column each."""
    model = RobotModel.from_robot("planar_2r")
    base = dx.base_parameters(model)
    assert base.count == 6
    rng = np.random.default_rng(5)
    pi = model.parameters()
    for _ in range(5):
        q, qd, qdd = rng.uniform(-3, 3, 2), rng.normal(size=2), rng.normal(size=2)
        Y = model.regressor(q, qd, qdd)
        assert np.allclose(base.regressor(Y) @ base.values(pi), Y @ pi, atol=EXACT)
        # a random parameter vector (any robot of this structure) too: the combination is structural
        pr = rng.normal(size=pi.shape)
        assert np.allclose(base.regressor(Y) @ base.values(pr), Y @ pr, atol=EXACT)
        # the manual's four parameters (with the URDF's values) give the same torque
        m1, m2, a1 = 1.0, 1.0, 1.0
        s72 = np.array([m1 * 0.5 + a1 * m2, 1.0 / 3.0 + a1**2 * m2, m2 * 0.3, 0.12])
        assert np.allclose(_s72_regressor(q, qd, qdd, a1) @ s72, model.inverse_dynamics(q, qd, qdd), atol=EXACT)
    # with the CoMs constrained to the link axes (no c_y, c_z columns, no products of inertia) the count is 4
    names = dx.standard_parameter_names(model)
    on_axis = [i for i, n in enumerate(names) if not n.startswith(("mcy", "mcz"))]
    W = np.vstack([model.regressor(rng.uniform(-3, 3, 2), rng.normal(size=2), rng.normal(size=2))[:, on_axis]
                   for _ in range(40)])
    s = np.linalg.svd(W, compute_uv=False)
    assert int(np.sum(s > 1e-8 * s[0])) == 4
