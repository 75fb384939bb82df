"""Dynamic-model exercises of the course that RobotModel does not cover (pure numpy + the model).

* standard body inertia matrices: solid parallelepiped and hollow cylinder (002 eqs. (33)-(34));
* the kinetic energy by the moving-frames algorithm on a DH table (002 §5.5.1, eqs. (37), (39)-(40)),
  equal to ½ q̇ᵀ M(q) q̇ of :class:`RobotModel` (002 eq. (38));
* the gravity term of a planar nR arm in closed form and its static balancing conditions
  (002 §5.6, eqs. (41)-(44), exercise §5.6.1);
* non-standard factorisations of the Coriolis/centrifugal vector c = S(q, q̇) q̇: an S′ with
  Ṁ − 2S′ still skew-symmetric and an S″ without that property (002 §5.9, exercise §5.9.2);
* the minimal (base) parameters of the regressor (002 §6, eqs. (52)-(53), §6.1) by QR with column
  pivoting of a stacked regressor.

References:
    002 eqs. (33)-(34), (37)-(44), (52)-(53), §5.5.1, §5.6.1, §5.9.2, §6.1; 003 (S7.2) (the 2R arm's
    minimal parameters).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rc2_control.kinematics import DHTable
from rc2_control.model import PARAMETER_NAMES, RobotModel

Array = NDArray[np.float64]


# --- standard body inertia matrices (002 §5.3.2) --------------------------------------------------------


def box_inertia(mass: float, a: float, b: float, c: float) -> Array:
    """Inertia of a homogeneous parallelepiped about its centre of mass, in its principal axes.

    I = m/12 diag(b² + c², a² + c², a² + b²), sides a, b, c along x, y, z [m].

    Returns:
        (3, 3) [kg m^2].

    References:
        002 eq. (33) (sides a "height", b "width", c "depth").
    """
    if mass < 0 or min(a, b, c) < 0:
        raise ValueError("mass and sides must be >= 0")
    return mass / 12.0 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])


def hollow_cylinder_inertia(mass: float, a: float, b: float, c: float) -> Array:
    """Inertia of a homogeneous hollow cylinder about its centre of mass, axis along x.

    I = m/12 diag(6 (a² + b²), 3a² + 3b² + c², 3a² + 3b² + c²): inner radius a, outer radius b,
    height c [m] (a = 0 gives the solid cylinder, m b²/2 about its axis).

    Returns:
        (3, 3) [kg m^2].

    References:
        002 eq. (34).
    """
    if mass < 0 or not 0 <= a <= b or c < 0:
        raise ValueError("need mass >= 0, 0 <= a <= b, c >= 0")
    t = 3 * a**2 + 3 * b**2 + c**2
    return mass / 12.0 * np.diag([6 * (a**2 + b**2), t, t])


# --- moving frames (002 §5.5.1) --------------------------------------------------------------------------


@dataclass(frozen=True)
class LinkInertia:
    """Inertial data of link i in DH frame i.

    Attributes:
        mass: m_i [kg].
        com: ^i r_{c,i}, position of the CoM in frame i (3,) [m].
        inertia: I_{c,i}, inertia about the CoM in frame i axes (3, 3) [kg m^2].
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]


def moving_frames_kinetic_energy(dh: DHTable, links: Sequence[LinkInertia], q: Sequence[float] | Array,
                                 qd: Sequence[float] | Array) -> tuple[float, list[float]]:
    """Kinetic energy by the moving-frames algorithm (standard DH, frame i at the end of link i).

    ^iω_i = ^{i-1}R_iᵀ [^{i-1}ω_{i-1} + (1 − σ_i) q̇_i z],
    ^iv_i = ^{i-1}R_iᵀ [^{i-1}v_{i-1} + σ_i q̇_i z] + ^iω_i × ^ir_{i-1,i},
    ^iv_{c,i} = ^iv_i + ^iω_i × ^ir_{c,i},  T_i = ½ m_i |^iv_{c,i}|² + ½ ^iω_iᵀ I_{c,i} ^iω_i
    (σ_i = 1 for a prismatic joint, z = (0, 0, 1); König's theorem, eq. (37)).

    Args:
        dh: standard DH table (one row per link; ``F`` rows carry no joint).
        links: one :class:`LinkInertia` per DH row.
        q, qd: joint positions and velocities (n_joints,).

    Returns:
        (T [J], [T_1, ..., T_rows]).

    References:
        002 §5.5.1, eqs. (37), (39)-(40).
    """
    if dh.convention != "standard":
        raise ValueError("moving frames: standard DH convention only")
    if len(links) != dh.n_rows:
        raise ValueError(f"need one LinkInertia per DH row ({dh.n_rows}), got {len(links)}")
    qv = np.asarray(q, dtype=float)
    qdv = np.asarray(qd, dtype=float)
    if qdv.shape != (dh.n_joints,):
        raise ValueError(f"qd must have {dh.n_joints} entries")
    frames = dh.frames(qv)
    z = np.array([0.0, 0.0, 1.0])
    w, v = np.zeros(3), np.zeros(3)
    parts: list[float] = []
    j = 0
    for i in range(dh.n_rows):
        A = np.linalg.inv(frames[i]) @ frames[i + 1]  # ^{i-1}A_i
        R, p = A[:3, :3], A[:3, 3]
        kind = dh.types[i]
        qdi = 0.0
        if kind != "F":
            qdi = float(qdv[j])
            j += 1
        sigma = 1.0 if kind == "P" else 0.0
        w = R.T @ (w + (1.0 - sigma) * qdi * z)
        v = R.T @ (v + sigma * qdi * z) + np.cross(w, R.T @ p)
        link = links[i]
        vc = v + np.cross(w, np.asarray(link.com, dtype=float))
        Ic = np.asarray(link.inertia, dtype=float)
        parts.append(float(0.5 * link.mass * vc @ vc + 0.5 * w @ Ic @ w))
    return float(sum(parts)), parts


# --- gravity of a planar arm and static balancing (002 §5.6) --------------------------------------------


def planar_gravity_coefficients(lengths: Sequence[float], masses: Sequence[float],
                                com_offsets: Sequence[float]) -> Array:
    """Coefficients a_k of U = g0 Σ_k a_k sin θ_k for a planar nR arm in a vertical plane.

    θ_k = q_1 + ... + q_k is the absolute angle of link k (from the horizontal), link k has length L_k,
    mass m_k and its CoM at distance d_k along the link from joint k (d_k < 0: a counterweight behind
    the joint). Then a_k = m_k d_k + L_k Σ_{i>k} m_i and the gravity term (002 eq. (44)) is
    g_j(q) = ∂U/∂q_j = g0 Σ_{k>=j} a_k cos θ_k.

    Returns:
        (n,) a [kg m].

    References:
        002 eqs. (41)-(44), §5.6.1.
    """
    L, m, d = (np.asarray(x, dtype=float) for x in (lengths, masses, com_offsets))
    if not L.shape == m.shape == d.shape:
        raise ValueError("lengths, masses and com_offsets must have the same length")
    tail = np.concatenate([np.cumsum(m[::-1])[::-1][1:], [0.0]])  # Σ_{i>k} m_i
    return np.asarray(m * d + L * tail, dtype=float)


def planar_gravity(q: Sequence[float] | Array, coefficients: Sequence[float] | Array, g0: float = 9.81) -> Array:
    """g(q) of a planar nR arm from :func:`planar_gravity_coefficients`: g_j = g0 Σ_{k>=j} a_k cos θ_k [N m]."""
    theta = np.cumsum(np.asarray(q, dtype=float))
    terms = g0 * np.asarray(coefficients, dtype=float) * np.cos(theta)
    return np.asarray(np.cumsum(terms[::-1])[::-1], dtype=float)


def balancing_com_offsets(lengths: Sequence[float], masses: Sequence[float]) -> Array:
    """CoM positions that statically balance a planar nR arm (g(q) ≡ 0 for every q).

    g ≡ 0 iff every a_k = 0 (the cos θ_k are independent functions): d_k = −L_k Σ_{i>k} m_i / m_k. The
    last link's CoM must sit on its joint axis, every other one behind its joint (a counterweight).

    Returns:
        (n,) d [m].

    References:
        002 §5.6 ("g(q) = 0 ... static balancing (distribution of masses)"), exercise §5.6.1.
    """
    L, m = np.asarray(lengths, dtype=float), np.asarray(masses, dtype=float)
    if np.any(m <= 0):
        raise ValueError("masses must be > 0")
    tail = np.concatenate([np.cumsum(m[::-1])[::-1][1:], [0.0]])
    return np.asarray(-L * tail / m, dtype=float)


# --- factorisations of the Coriolis vector (002 §5.9.2) ---------------------------------------------------


def _orthonormal_complement(qd: Array) -> Array:
    """Columns: an orthonormal basis of the vectors orthogonal to q̇ (n, n−1); any basis when q̇ = 0."""
    import scipy.linalg  # here, not at module level: importing the laws (every controller start) stays fast

    n = qd.shape[0]
    if float(np.linalg.norm(qd)) < 1e-12:
        return np.eye(n)[:, 1:]
    return np.asarray(scipy.linalg.null_space(qd.reshape(1, -1)), dtype=float)


def skew_preserving_factorisation(model: RobotModel, q: Array, qd: Array, alpha: float = 1.0) -> Array:
    """A non-standard S′ = S + α (u vᵀ − v uᵀ) with S′ q̇ = c(q, q̇) and Ṁ − 2S′ skew-symmetric.

    S is the Christoffel factorisation (002 eq. (36)); u, v ⟂ q̇ orthonormal, so the added matrix is
    skew (Ṁ − 2S′ = (Ṁ − 2S) − 2α(u vᵀ − v uᵀ) stays skew) and annihilates q̇ (S′ q̇ = S q̇). For n = 3
    this is S + α' [q̇]×. For n = 2 no such S′ ≠ S exists: a 2 x 2 skew matrix [[0, s], [−s, 0]] with
    zero product with q̇ ≠ 0 has s = 0.

    Raises:
        ValueError: n < 3.

    References:
        002 §5.9.2 (step 3: S′ = S + SS, SS skew, SS q̇ = 0).
    """
    n = model.nv
    if n < 3:
        raise ValueError("a skew-preserving factorisation different from Christoffel's needs n >= 3")
    qdv = np.asarray(qd, dtype=float)
    B = _orthonormal_complement(qdv)
    u, v = B[:, 0], B[:, 1]
    return model.coriolis(q, qdv) + alpha * (np.outer(u, v) - np.outer(v, u))


def non_skew_factorisation(model: RobotModel, q: Array, qd: Array, alpha: float = 1.0) -> Array:
    """A factorisation S″ = S + α e₁ vᵀ (v ⟂ q̇, unit) with S″ q̇ = c(q, q̇) but Ṁ − 2S″ not skew.

    The added matrix annihilates q̇ but is not skew: its symmetric part α (e₁ vᵀ + v e₁ᵀ)/2 is never zero for
    α ≠ 0 (v is a unit vector), so Ṁ − 2S″ is not skew-symmetric and the passivity property is lost.

    References:
        002 §5.9.2 (step 4).
    """
    qdv = np.asarray(qd, dtype=float)
    v = _orthonormal_complement(qdv)[:, 0]
    e1 = np.zeros(model.nv)
    e1[0] = 1.0
    return model.coriolis(q, qdv) + alpha * np.outer(e1, v)


# --- minimal (base) parameters (002 §6.1) ------------------------------------------------------------------


@dataclass(frozen=True)
class BaseParameters:
    """A minimal parametrisation Y π = Y_b π_b of the regressor (002 eq. (53): Y a = Y_π π).

    Attributes:
        independent: indices (into the standard parameters) of the columns kept (p_b,).
        dependent: indices of the other standard parameters: each enters the model only through the
            combinations K (or not at all: a zero column of K).
        combination: (p_b, p − p_b) matrix K with π_b = π[independent] + K π[dependent].
        names: readable names of the base parameters, e.g. ``m2+1*Iyy1`` (p_b,).
    """

    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    combination: Array
    names: tuple[str, ...]

    @property
    def count(self) -> int:
        return len(self.independent)

    def values(self, parameters: Array) -> Array:
        """π_b = π[independent] + K π[dependent] for the standard parameters π (p,)."""
        pi = np.asarray(parameters, dtype=float)
        return np.asarray(pi[list(self.independent)] + self.combination @ pi[list(self.dependent)], dtype=float)

    def regressor(self, Y: Array) -> Array:
        """Y_b = Y[:, independent] (rows of any number of stacked samples)."""
        return np.asarray(np.asarray(Y)[:, list(self.independent)], dtype=float)


def standard_parameter_names(model: RobotModel) -> list[str]:
    """Names ``m1, m1cx, ..., Izz1, m2, ...`` of :meth:`RobotModel.parameters` (body i = joint i)."""
    n_bodies = model.parameters().shape[0] // len(PARAMETER_NAMES)
    return [f"{p}{i + 1}" for i in range(n_bodies) for p in PARAMETER_NAMES]


def base_parameters(model: RobotModel, samples: int = 60, seed: int = 0, rtol: float = 1e-8,
                    sampler: Callable[[np.random.Generator], tuple[Array, Array, Array]] | None = None
                    ) -> BaseParameters:
    """The base parameters of a robot's regressor by QR with column pivoting (numerical, exact rank).

    A regressor W stacked over random states (q, q̇, q̈) has rank p_b = the number of base parameters.
    QR with column pivoting W P = Q [R11 R12; 0 0] picks p_b independent columns; the others satisfy
    W_2 = W_1 R11⁻¹ R12, hence Y π = Y_1 (π_1 + K π_2) with K = R11⁻¹ R12.

    Args:
        model: the robot.
        samples: number of random states stacked.
        seed: random seed.
        rtol: rank tolerance relative to |R11[0, 0]|.
        sampler: rng -> (q, q̇, q̈) (default uniform q in [−π, π] clipped to the joint limits, normal q̇, q̈).

    Returns:
        :class:`BaseParameters`.

    References:
        002 §6.1 (minimal parametrisation), eqs. (52)-(53).
    """
    import scipy.linalg  # here, not at module level: importing the laws (every controller start) stays fast

    rng = np.random.default_rng(seed)
    lo = np.maximum(model.lower_limit, -np.pi)
    hi = np.minimum(model.upper_limit, np.pi)

    def default(r: np.random.Generator) -> tuple[Array, Array, Array]:
        return r.uniform(lo, hi), r.normal(size=model.nv), r.normal(size=model.nv)

    draw = sampler or default
    W = np.vstack([model.regressor(*draw(rng)) for _ in range(samples)])
    _, R, perm = scipy.linalg.qr(W, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > rtol * diag[0]))
    indep = tuple(int(i) for i in perm[:rank])
    dep = tuple(int(i) for i in perm[rank:])
    K = np.linalg.solve(R[:rank, :rank], R[:rank, rank:])
    K[np.abs(K) < 1e-10] = 0.0
    names_std = standard_parameter_names(model)
    names = []
    for r_i, i in enumerate(indep):
        terms = [names_std[i]] + [f"{K[r_i, k]:+.4g}*{names_std[d]}" for k, d in enumerate(dep) if K[r_i, k] != 0.0]
        names.append("".join(terms))
    order = np.argsort(indep)  # present the base parameters in the order of the standard ones
    return BaseParameters(tuple(indep[k] for k in order), dep, K[order], tuple(names[k] for k in order))
