"""Inverse kinematics of spatial arms: Levenberg-Marquardt under joint limits, and 6-D CLIK.

:class:`LevenbergMarquardtIK` solves T(q) = T_d for the end-effector pose of a
:class:`rc2_control.model.RobotModel` (or any object with ``fk``, ``jacobian``, ``lower_limit``,
``upper_limit``), with the joint limits ENFORCED: every iterate is projected onto the box
[q_min, q_max], so a returned solution is always inside the limits, and a solve only counts as a
success when its pose error is below the tolerance. The iteration is damped least squares with
adaptive damping (Levenberg-Marquardt):

    e = [p_d − p; log(R_d Rᵀ)]           (6-D error; the rotation part is ϑ r, 003 (2.27)-(2.28))
    E = ½ eᵀ W e,   λ = μ (E + λ_0)      (damping grows with the error, shrinks near the solution)
    Δq = (Jᵀ W J + λ I)⁻¹ Jᵀ W e          (003 ch. 3 damped least-squares inverse; 002 eq. (11))
    q ← Π_[q_min, q_max](q + Δq)         (accepted when E decreases: μ ← μ/2, else μ ← 4 μ)

with random restarts drawn uniformly inside the limits from a seeded generator when a start
stalls (so runs are reproducible); each start is the best of a few draws by pose error
(:meth:`LevenbergMarquardtIK.initial_guess`).

:func:`clik_pose_step` is one step of the 6-D closed-loop inverse kinematics of 003 §3.7 with the
orientation error of :mod:`rc2_control.orientation`:

* axis-angle: ω = L⁻¹ (Lᵀ ω_d + K_O e_O) so that ė_O = −K_O e_O (003 (3.88)-(3.89));
* quaternion: ω = ω_d + K_O e_O (003 (3.96));
* Euler angles: q̇ = J_A^# (ẋ_d + K e) with the analytical Jacobian (003 (3.70)).

:class:`SphericalWristIK` is the decoupled (position, then orientation) closed-form solution of a
7-DOF arm with spherical shoulder and wrist (iiwa7), joint 3 being the redundancy parameter.

References:
    003 ch. 2 (2.27)-(2.28), ch. 3 §3.7 (CLIK, (3.70), (3.83)-(3.97)); 002 eqs. (9), (11).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from rc2_control import orientation as ori
from rc2_control.kinematics import analytic_jacobian, euler_rpy, euler_zyz

Array = NDArray[np.float64]

#: Default success tolerance on |e| = |[Δp; ϑ r]| (m and rad mixed, 1 mm ~ 1 mrad): 1e-9 is far
#: below any physical need and reached in one or two Gauss-Newton steps once converging.
POSE_TOL = 1e-9


class PoseModel(Protocol):
    """What the solvers need from :class:`rc2_control.model.RobotModel`."""

    nv: int
    lower_limit: Array
    upper_limit: Array

    def fk(self, q: Array, frame: str | None = None) -> Array: ...

    def jacobian(self, q: Array, frame: str | None = None) -> Array: ...


def ik_error(T_d: Array, T: Array) -> Array:
    """e = [p_d − p; log(R_d Rᵀ)] (6,), the error LM drives to zero (|rotation part| = error angle).

    Scalar fast path of :func:`rc2_control.orientation.rotation_vector` away from ϑ = π (it runs in the
    LM inner loop).
    """
    E = T_d[:3, :3] @ T[:3, :3].T
    vx, vy, vz = float(E[2, 1] - E[1, 2]), float(E[0, 2] - E[2, 0]), float(E[1, 0] - E[0, 1])
    s2 = math.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin ϑ
    c = 0.5 * (float(E[0, 0] + E[1, 1] + E[2, 2]) - 1.0)
    out = np.empty(6)
    out[:3] = T_d[:3, 3] - T[:3, 3]
    if c > -0.99:  # ϑ < ~172°: the skew part is well conditioned
        angle = math.atan2(0.5 * s2, c)
        k = 0.5 if s2 < 1e-12 else angle / s2  # ϑ / (2 sin ϑ) -> 1/2 as ϑ -> 0
        out[3], out[4], out[5] = k * vx, k * vy, k * vz
    else:
        out[3:] = ori.rotation_vector(E)
    return out


@dataclass(frozen=True)
class IKSolution:
    """Result of :meth:`LevenbergMarquardtIK.solve`.

    Attributes:
        q: joint positions (n,), always inside the limits.
        success: pose error below the tolerance.
        error: final |e| (see :func:`ik_error`).
        iterations: LM iterations over all starts.
        restarts: number of starts beyond the first.
    """

    q: Array
    success: bool
    error: float
    iterations: int
    restarts: int


class LevenbergMarquardtIK:
    """Joint-limited Levenberg-Marquardt IK with seeded random restarts (see the module docstring).

    Args:
        model: the kinematic model (its ``lower_limit``/``upper_limit`` are the enforced box;
            infinite limits are replaced by ±π for drawing restarts).
        frame: frame to place (``None`` = the model's end effector).
        tol: success tolerance on |e|.
        max_iter: LM iterations per start (short starts and many restarts: a start that has not
            converged in 15 iterations is usually stuck against a limit or in a local minimum;
            measured on iiwa7: 28 iterations per pose on average, against 108 with 100 per start).
        max_restarts: random restarts after the first start.
        weights: W diagonal (6,), position rows then orientation rows.
        seed: seed of the restart generator.
        lambda0, mu0: damping λ = μ (E + λ0), μ starting at mu0 (halved on success, ×4 on failure).
        margin: the box is shrunk by this much on each side [rad or m], so solutions stay strictly
            inside the limits.
    """

    def __init__(self, model: PoseModel, frame: str | None = None, *, tol: float = POSE_TOL,
                 max_iter: int = 15, max_restarts: int = 100, weights: Sequence[float] | None = None,
                 seed: int = 0, margin: float = 1e-6, lambda0: float = 1e-6, mu0: float = 0.3,
                 candidates: int = 8) -> None:
        self.model = model
        self.frame = frame
        self.tol = float(tol)
        self.max_iter = int(max_iter)
        self.max_restarts = int(max_restarts)
        self.W = np.ones(6) if weights is None else np.asarray(weights, dtype=float).reshape(6)
        if not (np.all(self.W > 0) and np.all(np.isfinite(self.W))):
            raise ValueError(f"weights must be 6 positive finite numbers, got {self.W.tolist()}")
        lo = np.asarray(model.lower_limit, dtype=float)
        hi = np.asarray(model.upper_limit, dtype=float)
        self.lo = np.where(np.isfinite(lo), lo + margin, -np.inf)
        self.hi = np.where(np.isfinite(hi), hi - margin, np.inf)
        self._draw_lo = np.where(np.isfinite(lo), self.lo, -math.pi)
        self._draw_hi = np.where(np.isfinite(hi), self.hi, math.pi)
        self.lambda0 = float(lambda0)
        self.mu0 = float(mu0)
        if int(candidates) < 1:
            raise ValueError(f"candidates must be >= 1, got {candidates}")
        self.candidates = int(candidates)
        self.rng = np.random.default_rng(seed)
        self._eye = np.eye(int(model.nv))
        self._fast = self._pinocchio_run()

    def random_configuration(self) -> Array:
        """A configuration drawn uniformly inside the (restart) box."""
        return np.asarray(self.rng.uniform(self._draw_lo, self._draw_hi), dtype=float)

    def initial_guess(self, T_d: Array) -> Array:
        """The start of a solve or restart: of ``candidates`` uniform draws, the one whose pose is nearest T_d.

        Nearest by |Δp|² + (0.1 m)² ϑ² (the forward kinematics only, no Jacobian): on iiwa7, 8 draws
        halve the LM iterations of a solve (median 21.5 -> 9 on 200 random poses) for the cost of ~8 FK.
        """
        if self.candidates == 1:
            return self.random_configuration()
        cands = self.rng.uniform(self._draw_lo, self._draw_hi, size=(self.candidates, self._draw_lo.size))
        if self._fast is not None:
            return np.asarray(cands[self._fast[1](T_d, cands)], dtype=float)
        p_d, R_d = T_d[:3, 3], T_d[:3, :3]
        best, best_cost = 0, math.inf
        for i in range(self.candidates):
            T = self.model.fk(cands[i], self.frame)
            dp = p_d - T[:3, 3]
            c = 0.5 * (float(np.trace(R_d @ T[:3, :3].T)) - 1.0)
            cost = float(dp @ dp) + 0.01 * math.acos(max(-1.0, min(1.0, c))) ** 2
            if cost < best_cost:
                best, best_cost = i, cost
        return np.asarray(cands[best], dtype=float)

    def _fk_jacobian(self, q: Array) -> tuple[Array, Array]:
        both = getattr(self.model, "fk_jacobian", None)  # one kinematics pass when the model offers it
        if both is not None:
            T, J = both(q, self.frame)
            return np.asarray(T, dtype=float), np.asarray(J, dtype=float)
        return self.model.fk(q, self.frame), self.model.jacobian(q, self.frame)

    def _pinocchio_run(self) -> tuple[Callable[[Array, Array], tuple[Array, float, int]],
                                      Callable[[Array, Array], int]] | None:
        """(LM start, best-candidate index) over Pinocchio directly, for a RobotModel without coordinate
        mapping and with unit weights; else None (the generic loop runs).

        Per iteration: one ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED; it places the frame too), the
        rotation error by ``pin.log3`` (C++), and the step by the push-through identity
        Δq = (JᵀJ + λI)⁻¹ Jᵀe = Jᵀ (J Jᵀ + λI)⁻¹ e: one 6 x 6 solve instead of an n x n one, through
        numpy's LAPACK gufunc without the ``np.linalg.solve`` wrapper (whose argument checks cost more
        than the solve; measured: a Cholesky factor plus two general solves was slower still, numpy
        having no triangular solve). J Jᵀ + λI is symmetric positive definite for λ > 0. Same
        iterates as :meth:`_run_generic` to round-off.
        """
        import pinocchio as pin

        pm = getattr(self.model, "_model", None)
        data = getattr(self.model, "_data", None)
        frame_id = getattr(self.model, "frame_id", None)
        if (pm is None or data is None or frame_id is None or pm.nq != pm.nv or pm.nv != self.model.nv
                or not np.all(self.W == 1.0)):
            return None
        try:
            from numpy.linalg import _umath_linalg

            solve6: Callable[[Array, Array], Array] = _umath_linalg.solve1
        except (ImportError, AttributeError):  # another numpy layout: the public wrapper
            solve6 = np.linalg.solve  # type: ignore[assignment]
        fid = frame_id(self.frame)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        cfj, log3, oMf = pin.computeFrameJacobian, pin.log3, data.oMf
        fkin, place = pin.forwardKinematics, pin.updateFramePlacement
        lo, hi, tol, lambda0, max_iter = self.lo, self.hi, self.tol, self.lambda0, self.max_iter
        maximum, minimum, vdot, dot = np.maximum, np.minimum, np.vdot, np.dot
        diag6 = np.arange(6)
        sqrt, acos = math.sqrt, math.acos

        def pose_err(R_d: Array, p_d: Array, q: Array) -> tuple[Array, Array, float]:
            J = cfj(pm, data, q, fid, lwa)
            M = oMf[fid]
            e = np.empty(6)
            e[:3] = p_d - M.translation
            e[3:] = log3(dot(R_d, M.rotation.T))
            return J, e, float(dot(e, e))

        def run(T_d: Array, q: Array) -> tuple[Array, float, int]:
            R_d, p_d = T_d[:3, :3], T_d[:3, 3]
            J, e, ee = pose_err(R_d, p_d, q)
            E = 0.5 * ee
            mu = self.mu0
            stall = 0
            it = 0
            for it in range(1, max_iter + 1):
                if sqrt(ee) < tol:
                    return q, sqrt(ee), it - 1
                A = dot(J, J.T)
                A[diag6, diag6] += mu * (E + lambda0)
                q_new = q + dot(J.T, solve6(A, e))
                maximum(q_new, lo, out=q_new)
                minimum(q_new, hi, out=q_new)
                J_new, e_new, ee_new = pose_err(R_d, p_d, q_new)
                E_new = 0.5 * ee_new
                if E_new < E:
                    stall = stall + 1 if E - E_new < 1e-6 * E and E > 1e-12 else 0
                    q, e, E, ee, J = q_new, e_new, E_new, ee_new, J_new
                    mu = max(mu * 0.5, 1e-9)
                else:
                    mu *= 4.0
                    stall += 1
                if stall > 12 or mu > 1e8:
                    break
            return q, sqrt(ee), it

        def best(T_d: Array, cands: Array) -> int:
            R_d, p_d = T_d[:3, :3], T_d[:3, 3]
            k, best_cost = 0, math.inf
            for i in range(cands.shape[0]):
                fkin(pm, data, cands[i])
                M = place(pm, data, fid)
                dp = p_d - M.translation
                c = 0.5 * (float(vdot(R_d, M.rotation)) - 1.0)
                cost = float(dot(dp, dp)) + 0.01 * acos(max(-1.0, min(1.0, c))) ** 2
                if cost < best_cost:
                    k, best_cost = i, cost
            return k

        return run, best

    def _run(self, T_d: Array, q: Array) -> tuple[Array, float, int]:
        """One LM start from q (already inside the box): (q, |e|, iterations)."""
        if self._fast is not None:
            return self._fast[0](T_d, q)
        return self._run_generic(T_d, q)

    def _run_generic(self, T_d: Array, q: Array) -> tuple[Array, float, int]:
        """One LM start from q over ``fk``/``jacobian`` (any :class:`PoseModel`)."""
        W = self.W
        T, J = self._fk_jacobian(q)
        e = ik_error(T_d, T)
        E = 0.5 * float(e @ (W * e))
        mu = self.mu0
        stall = 0
        for it in range(1, self.max_iter + 1):
            if math.sqrt(float(e @ e)) < self.tol:
                return q, math.sqrt(float(e @ e)), it - 1
            JtW = J.T * W
            lam = mu * (E + self.lambda0)
            dq = np.linalg.solve(JtW @ J + lam * self._eye, JtW @ e)
            q_new = np.clip(q + dq, self.lo, self.hi)
            T_new, J_new = self._fk_jacobian(q_new)  # J at the trial point is reused when it is accepted
            e_new = ik_error(T_d, T_new)
            E_new = 0.5 * float(e_new @ (W * e_new))
            if E_new < E:
                stall = stall + 1 if E - E_new < 1e-6 * E and E > 1e-12 else 0
                q, e, E, J = q_new, e_new, E_new, J_new
                mu = max(mu * 0.5, 1e-9)
            else:
                mu *= 4.0
                stall += 1
            if stall > 12 or mu > 1e8:  # stuck in a local minimum (often against a limit): restart
                return q, math.sqrt(float(e @ e)), it
        return q, math.sqrt(float(e @ e)), self.max_iter

    def solve(self, T_d: Array, q0: Sequence[float] | Array | None = None) -> IKSolution:
        """Solve for the pose ``T_d`` (4x4 homogeneous, world frame) from ``q0`` (default: a random start).

        Returns:
            The best solution found; ``success`` tells whether its error is below ``tol``.
        """
        Td = np.asarray(T_d, dtype=float)
        if Td.shape != (4, 4) or not np.all(np.isfinite(Td)):
            raise ValueError("T_d must be a finite 4x4 homogeneous transform")
        q = self.initial_guess(Td) if q0 is None else np.clip(np.asarray(q0, dtype=float), self.lo, self.hi)
        best_q, best_err, total = q, math.inf, 0
        for k in range(self.max_restarts + 1):
            if k > 0:
                q = self.initial_guess(Td)
            q, err, its = self._run(Td, q)
            total += its
            if err < best_err:
                best_q, best_err = q, err
            if best_err < self.tol:
                return IKSolution(best_q.copy(), True, best_err, total, k)
        return IKSolution(best_q.copy(), False, best_err, total, self.max_restarts)


# --- 6-D CLIK (003 §3.7) -----------------------------------------------------------------------------


def pose_task(model: PoseModel, q: Array, T_d: Array, v_d: Array, kp: float, ko: float,
              kind: ori.ErrorKind = "axis_angle", frame: str | None = None,
              euler_rate: Array | None = None) -> tuple[Array, Array, Array]:
    """The 6-D pose task of CLIK at q: (J_task (6 x n), v_task (6,), error [e_P; e_O] (6,)).

    Any q̇ with J_task q̇ = v_task gives ė_P = −kp e_P and the orientation error dynamics of the
    module docstring; redundancy resolution (:mod:`rc2_control.redundancy`: projected gradient,
    reduced gradient, task priority, SNS) takes (J_task, v_task) as its first task.

    Args:
        model: kinematic model.
        q: joint positions (n,).
        T_d: desired pose (4x4).
        v_d: desired [ṗ_d; ω_d] (6,) (for Euler errors the angular part is ignored; pass the Euler
            rates in ``euler_rate``).
        kp, ko: position and orientation gains [1/s].
        kind: orientation error, see :mod:`rc2_control.orientation`.
        euler_rate: φ̇_d (3,) for the Euler kinds (default 0).

    References:
        003 (3.70), (3.88)-(3.89) (axis-angle: J_task = J, v = [ṗ_d + kp e_P; L⁻¹ (Lᵀ ω_d + ko e_O)]),
        (3.96) (quaternion: v = [...; ω_d + ko e_O]), Euler: J_task = J_A, v = [...; φ̇_d + ko e_O].
    """
    T = model.fk(q, frame)
    J = model.jacobian(q, frame)
    R_d, R_e = T_d[:3, :3], T[:3, :3]
    e_p = T_d[:3, 3] - T[:3, 3]
    e_o = ori.orientation_error(R_d, R_e, kind)
    v_lin = v_d[:3] + kp * e_p
    err = np.concatenate([e_p, e_o])
    if kind == "axis_angle":
        L = ori.axis_angle_L(R_d, R_e)
        return J, np.concatenate([v_lin, np.linalg.solve(L, L.T @ v_d[3:] + ko * e_o)]), err
    if kind == "quaternion":
        return J, np.concatenate([v_lin, v_d[3:] + ko * e_o]), err
    convention = "zyz" if kind == "euler_zyz" else "rpy"
    angles = euler_zyz(R_e) if convention == "zyz" else euler_rpy(R_e)
    JA = analytic_jacobian(J, angles, convention)  # type: ignore[arg-type]
    rate = np.zeros(3) if euler_rate is None else np.asarray(euler_rate, dtype=float)
    return JA, np.concatenate([v_lin, rate + ko * e_o]), err


def clik_pose_step(model: PoseModel, q: Array, T_d: Array, v_d: Array, kp: float, ko: float,
                   kind: ori.ErrorKind = "axis_angle", frame: str | None = None,
                   euler_rate: Array | None = None, qd0: Array | None = None) -> tuple[Array, Array]:
    """One 6-D CLIK joint velocity q̇ = J_task^# v_task + (I − J_task^# J_task) q̇_0 and the error (6,).

    J^# is the Moore-Penrose inverse (J⁻¹ for 6 joints, 002 eq. (9) beyond); ``qd0`` is an optional
    preferred joint velocity projected in the null space of the pose task (002 eqs. (12)-(15)).
    See :func:`pose_task` for the arguments.
    """
    J, v, err = pose_task(model, q, T_d, v_d, kp, ko, kind, frame, euler_rate)
    Jp = np.linalg.pinv(J)
    qd = Jp @ v
    if qd0 is not None:
        qd = qd + np.asarray(qd0, dtype=float) - Jp @ (J @ np.asarray(qd0, dtype=float))
    return np.asarray(qd, dtype=float), err


# --- decoupled solution of a 7-DOF arm with spherical shoulder and wrist (S-R-S, e.g. iiwa7) ------------


def _rz(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _wrap_pi(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def two_axis_angles(A: Array, u: Array, w: Array, tol: float = 1e-9) -> list[tuple[float, float]]:
    """All (α, β) with Rz(α) A Rz(β) u = w (|u| = |w|): two successive rotations about z axes.

    The z row gives w_z = (Aᵀe_z)ᵀ Rz(β) u = P cos β + Q sin β + const (two β at most), then α turns
    the xy projection of A Rz(β) u onto that of w (the subproblem behind the decoupled solutions of
    003 ch. 2: spherical wrist angles, and here the spherical shoulder too).
    """
    a = A[2]
    P = a[0] * u[0] + a[1] * u[1]
    Q = a[1] * u[0] - a[0] * u[1]
    R = w[2] - a[2] * u[2]
    h = math.hypot(P, Q)
    if h < tol:  # u along the second axis (or A maps it to z): β is free, keep β = 0
        betas = [0.0]
    else:
        c = R / h
        if abs(c) > 1.0 + 1e-9:
            return []
        d = math.acos(max(-1.0, min(1.0, c)))
        base = math.atan2(Q, P)
        betas = [base + d] if d < 1e-12 else [base + d, base - d]
    out = []
    for b in betas:
        x = A @ (_rz(b) @ u)
        if math.hypot(x[0], x[1]) < tol:  # on the first axis: α is free
            alpha = 0.0
        else:
            alpha = math.atan2(w[1], w[0]) - math.atan2(x[1], x[0])
        out.append((_wrap_pi(alpha), _wrap_pi(b)))
    return out


#: Link frames of iiwa7's URDF, base to flange.
IIWA_LINKS: tuple[str, ...] = tuple(f"lbr_iiwa_link_{k}" for k in range(1, 8))


class SphericalWristIK:
    """Decoupled IK of a 7-DOF S-R-S arm (iiwa7): joint 3 given, position then orientation.

    The shoulder S (joints 1-3 meet there), the elbow (joint 4) and the wrist centre W (joints 5-7
    meet there) make the 7-DOF arm a 6-DOF one with a spherical wrist once q3 (the redundancy
    parameter) is chosen:

    1. W = p_d − R_d d_W (d_W: W in the tool frame, constant);
    2. q4 from |W − S|² = C0 + C1 cos q4 + C2 sin q4 (two elbow solutions);
    3. q1, q2 from Rz(q1) A_2 Rz(q2) u(q3, q4) = W − S (two shoulder solutions, :func:`two_axis_angles`);
    4. q5, q6, q7 from R_4ᵀ R_d (two wrist solutions), as for a spherical wrist (003 ch. 2, (S2.x)
       spherical wrist: inverse orientation from ZYZ-like angles).

    Up to 8 solutions per q3; those inside the joint limits are returned, nearest to ``q_ref`` first.

    Args:
        model: kinematic model with the URDF frames below.
        link_frames: the 7 link frames (joint k moves link_frames[k-1]) — their origins give S
            (link 2), the elbow (link 4) and W (link 6).

    Raises:
        ValueError: the geometry is not S-R-S (axes 1-3 or 5-7 do not meet, checked at random q).

    References:
        003 ch. 2 (inverse kinematics: decoupling of position and orientation for a spherical wrist).
    """

    def __init__(self, model: PoseModel, link_frames: Sequence[str] = IIWA_LINKS, frame: str | None = None,
                 tol: float = 1e-9) -> None:
        if len(link_frames) != 7 or model.nv != 7:
            raise ValueError("SphericalWristIK is for 7-joint arms (7 link frames)")
        self.model, self.frames, self.frame, self.tol = model, tuple(link_frames), frame, float(tol)
        z = np.zeros(7)
        R0 = [np.eye(3)] + [model.fk(z, f)[:3, :3] for f in self.frames]
        self.A = [R0[k].T @ R0[k + 1] for k in range(7)]  # fixed rotation before joint k+1's Rz(q)
        T_tool0 = model.fk(z, frame)
        self.A_tool = R0[7].T @ T_tool0[:3, :3]
        self.S = model.fk(z, self.frames[1])[:3, 3]
        W0 = model.fk(z, self.frames[5])[:3, 3]
        self.d_W = T_tool0[:3, :3].T @ (W0 - T_tool0[:3, 3])
        rng = np.random.default_rng(0)
        for _ in range(3):  # S and d_W must not depend on q: the geometry is S-R-S
            q = rng.uniform(-1.0, 1.0, 7)
            T = model.fk(q, frame)
            W = model.fk(q, self.frames[5])[:3, 3]
            if (np.linalg.norm(model.fk(q, self.frames[1])[:3, 3] - self.S) > 1e-9
                    or np.linalg.norm(T[:3, :3].T @ (W - T[:3, 3]) - self.d_W) > 1e-9):
                raise ValueError("the arm is not S-R-S (shoulder or wrist axes do not meet): no decoupled solution")
        sw2 = []
        for q4 in (0.0, 0.5 * math.pi, math.pi):
            qq = np.zeros(7)
            qq[3] = q4
            sw2.append(float(np.sum((model.fk(qq, self.frames[5])[:3, 3] - self.S) ** 2)))
        self.C0 = 0.5 * (sw2[0] + sw2[2])
        self.C1 = 0.5 * (sw2[0] - sw2[2])
        self.C2 = sw2[1] - self.C0
        self.lo = np.asarray(model.lower_limit, dtype=float)
        self.hi = np.asarray(model.upper_limit, dtype=float)

    def solve_all(self, T_d: Array, q3: float, q_ref: Array | None = None) -> list[Array]:
        """Every solution (7,) inside the joint limits for the pose T_d with joint 3 at ``q3``."""
        Td = np.asarray(T_d, dtype=float)
        R_d, p_d = Td[:3, :3], Td[:3, 3]
        w = p_d + R_d @ self.d_W - self.S
        h = math.hypot(self.C1, self.C2)
        c = (float(w @ w) - self.C0) / h
        if abs(c) > 1.0 + 1e-9:
            return []
        d = math.acos(max(-1.0, min(1.0, c)))
        base = math.atan2(self.C2, self.C1)
        sols: list[Array] = []
        for q4 in {_wrap_pi(base + d), _wrap_pi(base - d)}:
            qq = np.zeros(7)
            qq[2], qq[3] = q3, q4
            u = self.A[1].T @ (self.model.fk(qq, self.frames[5])[:3, 3] - self.S)  # S->W in frame 2's joint axes
            for q1, q2 in two_axis_angles(self.A[1], u, w):
                qq[0], qq[1] = q1, q2
                R4 = self.model.fk(qq, self.frames[3])[:3, :3]
                M = self.A[4].T @ R4.T @ R_d @ self.A_tool.T  # = Rz(q5) A6 Rz(q6) A7 Rz(q7)
                for q5, q6 in two_axis_angles(self.A[5], self.A[6][:, 2], M[:, 2]):
                    N = (_rz(q5) @ self.A[5] @ _rz(q6) @ self.A[6]).T @ M
                    q7 = math.atan2(N[1, 0], N[0, 0])
                    q = np.array([q1, q2, q3, q4, q5, q6, q7])
                    if np.all(q >= self.lo) and np.all(q <= self.hi):
                        sols.append(q)
        ok = [q for q in sols if float(np.linalg.norm(ik_error(Td, self.model.fk(q, self.frame)))) < self.tol]
        if q_ref is not None:
            ok.sort(key=lambda q: float(np.linalg.norm(q - q_ref)))
        return ok
