"""Orientation representations and errors (003 ch. 2 (2.19)-(2.33), ch. 3 §3.7.3).

Oracles: rebuilding R from the extracted angles (identity), Rodrigues' formula, the book's
definitions of the errors, and finite differences for ė_O = Lᵀ ω_d − L ω_e (003 (3.86)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rc2_control import kinematics as kin
from rc2_control import orientation as ori

EXACT = 1e-12  # identities evaluated in double precision on O(1) numbers
FD = 1e-6  # central finite differences with h = 1e-6 on smooth O(1) functions: error O(h²) + round-off/h


def _random_rotations(n: int, seed: int = 16) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [ori.rotation_from_vector(rng.normal(size=3)) for _ in range(n)]


# --- Euler angles at the representation singularities (the failing cases of issue 16) --------------

C, S = math.cos(0.7), math.sin(0.7)
# Written with exact zeros, as a user (or a symbolic FK) writes them: Ry(π) Rz(0.7), Ry(±π/2) Rx(0.7).
EXACT_Y_PI = np.array([[-C, S, 0.0], [S, C, 0.0], [0.0, 0.0, -1.0]])
EXACT_PITCH_UP = np.array([[0.0, S, C], [0.0, C, -S], [-1.0, 0.0, 0.0]])
EXACT_PITCH_DOWN = np.array([[0.0, -S, -C], [0.0, C, -S], [1.0, 0.0, 0.0]])
TINY = ori.rotation_from_vector([3e-15, -2e-15, 1e-15])  # FK round-off: sin/cos of the singular axis ~1e-15

SINGULAR_ZYZ = [np.eye(3), ori.rot_z3(0.7), EXACT_Y_PI, TINY, EXACT_Y_PI @ TINY,
                ori.rot_z3(0.3) @ ori.rot_y3(math.pi) @ ori.rot_z3(-0.4)]
SINGULAR_RPY = [EXACT_PITCH_UP, EXACT_PITCH_DOWN, EXACT_PITCH_UP @ TINY, EXACT_PITCH_DOWN @ TINY,
                ori.rot_z3(0.5) @ ori.rot_y3(math.pi / 2) @ ori.rot_x3(0.2),
                ori.rot_z3(-0.3) @ ori.rot_y3(-math.pi / 2) @ ori.rot_x3(1.1)]
SINGULAR_TOL = 1e-11  # the rebuilt R differs from R by the ~1e-15 perturbation amplified at most ~1e3


def test_euler_zyz_of_identity_is_zero() -> None:
    assert np.allclose(kin.euler_zyz(np.eye(3)), [0.0, 0.0, 0.0], atol=EXACT)


@pytest.mark.parametrize("k", range(len(SINGULAR_ZYZ)))
def test_euler_zyz_rebuilds_the_rotation_at_theta_0_and_pi(k: int) -> None:
    R = SINGULAR_ZYZ[k]
    assert np.allclose(ori.matrix_from_euler(kin.euler_zyz(R), "zyz"), R, atol=SINGULAR_TOL)


@pytest.mark.parametrize("k", range(len(SINGULAR_RPY)))
def test_euler_rpy_rebuilds_the_rotation_at_pitch_plus_minus_half_pi(k: int) -> None:
    R = SINGULAR_RPY[k]
    angles = kin.euler_rpy(R)
    assert abs(abs(angles[1]) - math.pi / 2) < 1e-7  # pitch from atan2 of a value ~ 1e-17
    assert np.allclose(ori.matrix_from_euler(angles, "rpy"), R, atol=SINGULAR_TOL)


@pytest.mark.parametrize("convention", ["zyz", "rpy"])
def test_euler_round_trip_on_random_rotations(convention: str) -> None:
    extract = kin.euler_zyz if convention == "zyz" else kin.euler_rpy
    for R in _random_rotations(50):
        assert np.allclose(ori.matrix_from_euler(extract(R), convention), R, atol=1e-10)  # type: ignore[arg-type]


# --- representations ---------------------------------------------------------------------------------


def test_axis_angle_and_quaternion_round_trip_including_angle_pi() -> None:
    Rs = [*_random_rotations(30), ori.rotation_from_axis_angle([1, 2, 3], math.pi),
          ori.rotation_from_axis_angle([0, 0, 1], math.pi - 1e-08), np.eye(3)]
    for R in Rs:
        r, angle = ori.axis_angle(R)
        assert np.allclose(ori.rotation_from_axis_angle(r, angle), R, atol=1e-9)  # sqrt(eps)-level near π
        quat = ori.quaternion_from_matrix(R)
        assert abs(np.linalg.norm(quat) - 1.0) < EXACT and quat[3] >= 0
        assert np.allclose(ori.matrix_from_quaternion(quat), R, atol=1e-12)


def test_quaternion_product_matches_the_matrix_product() -> None:
    A, B = _random_rotations(2, seed=3)
    qab = ori.quaternion_multiply(ori.quaternion_from_matrix(A), ori.quaternion_from_matrix(B))
    assert np.allclose(ori.matrix_from_quaternion(qab), A @ B, atol=EXACT)


def test_slerp_is_the_constant_axis_rotation() -> None:
    R0, R1 = _random_rotations(2, seed=5)
    r, angle = ori.axis_angle(R1 @ R0.T)
    q0, q1 = ori.quaternion_from_matrix(R0), ori.quaternion_from_matrix(R1)
    for s in (0.0, 0.25, 0.5, 1.0):
        expected = ori.rotation_from_axis_angle(r, s * angle) @ R0
        assert np.allclose(ori.matrix_from_quaternion(ori.slerp(q0, q1, s)), expected, atol=1e-12)


# --- orientation errors ------------------------------------------------------------------------------


def test_axis_angle_error_is_r_sin_theta() -> None:
    Re = _random_rotations(1, seed=7)[0]
    r = np.array([0.2, -0.5, 0.8]) / np.linalg.norm([0.2, -0.5, 0.8])
    Rd = ori.rotation_from_axis_angle(r, 0.9) @ Re  # R(ϑ, r) = R_d R_eᵀ, 003 (3.84)
    assert np.allclose(ori.orientation_error(Rd, Re, "axis_angle"), r * math.sin(0.9), atol=EXACT)
    # quaternion error Δε = sin(ϑ/2) r (003 (3.91) with ΔQ = Q_d * Q_e⁻¹)
    assert np.allclose(ori.orientation_error(Rd, Re, "quaternion"), r * math.sin(0.45), atol=EXACT)


@pytest.mark.parametrize("convention", ["zyz", "rpy"])
def test_euler_error_is_the_difference_of_angles(convention: str) -> None:
    a_e = np.array([0.3, 0.8, -0.4])
    a_d = a_e + np.array([0.1, -0.2, 0.05])
    Rd, Re = ori.matrix_from_euler(a_d, convention), ori.matrix_from_euler(a_e, convention)  # type: ignore[arg-type]
    assert np.allclose(ori.orientation_error(Rd, Re, f"euler_{convention}"), a_d - a_e, atol=EXACT)  # type: ignore[arg-type]


def test_axis_angle_error_derivative_is_LT_omega_d_minus_L_omega_e() -> None:
    Re0, Rd0 = _random_rotations(2, seed=11)
    Rd0 = ori.rotation_from_axis_angle([1, 1, 0], 0.6) @ Re0
    w_e, w_d = np.array([0.3, -0.2, 0.5]), np.array([-0.1, 0.4, 0.2])
    h = 1e-6

    def err(t: float) -> np.ndarray:
        return ori.orientation_error(ori.rotation_from_vector(w_d * t) @ Rd0, ori.rotation_from_vector(w_e * t) @ Re0)

    e_dot = (err(h) - err(-h)) / (2 * h)
    L = ori.axis_angle_L(Rd0, Re0)
    assert np.allclose(e_dot, L.T @ w_d - L @ w_e, atol=FD)


def test_orientation_error_rejects_an_unknown_kind() -> None:
    with pytest.raises(ValueError, match="kind"):
        ori.orientation_error(np.eye(3), np.eye(3), "rodrigues")  # type: ignore[arg-type]


def test_quaternion_error_is_the_book_formula() -> None:
    for Rd, Re in zip(_random_rotations(20, seed=21), _random_rotations(20, seed=22), strict=True):
        qd, qe = ori.quaternion_from_matrix(Rd), ori.quaternion_from_matrix(Re)
        if float(qd @ qe) < 0:  # −Q_e is the same rotation; the book's Δη ≥ 0 picks this sign
            qe = -qe
        eps_d, eps_e = qd[:3], qe[:3]
        book = qe[3] * eps_d - qd[3] * eps_e - np.cross(eps_d, eps_e)  # 003 (3.91)
        assert np.allclose(ori.orientation_error(Rd, Re, "quaternion"), book, atol=EXACT)
