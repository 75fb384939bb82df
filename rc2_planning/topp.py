"""Time-optimal timing of a given joint path under torque, velocity and acceleration limits.

A path ``q(s)``, ``s`` in ``[s_start, s_end]``, is timed by a monotone ``s(t)``. Along it
``qd = q' sd`` and ``qdd = q' sdd + q'' sd^2`` (``'`` = d/ds), and the dynamic model
``tau = M(q) qdd + C(q, qd) qd + g(q)`` (002 eq. (31)) becomes, because ``C(q, qd) qd`` is quadratic in
``qd``,

    tau(s) = a(s) sdd + b(s) sd^2 + c(s),   a = M q',   b = M q'' + C(q, q') q',   c = g(q).

With ``x = sd^2`` (so that ``dx/ds = 2 sdd``) every limit is, at each ``s``, a pair of linear
inequalities in ``(x, sdd)``: torque ``|a sdd + b x + c| <= tau_max``, acceleration
``|q' sdd + q'' x| <= qdd_max``, velocity ``q'^2 x <= qd_max^2``. The minimum-time motion keeps ``sd``
as large as these allow: it is bang-bang in the active limit (002 §21.0.4 finds the same bang
structure for one link along a fixed law; here the law itself is free).

Discretisation (exact, not collocated). On a grid ``s_0 < ... < s_N`` the path acceleration is
constant on each interval, ``sdd = u_i``, so ``x(s) = x_i + 2 u_i (s - s_i)`` is linear in ``s`` and the
timed motion on the interval is known exactly: ``sd`` is linear in time and the interval lasts
``2 (s_{i+1} - s_i) / (sqrt(x_i) + sqrt(x_{i+1}))``. The limits are imposed on the *whole* interval:
at ``subdivisions + 1`` points of it (both ends included) with the ``x(s)`` of that interval, then
checked at ``check_points`` further points between those (plus a curvature allowance for what lies
between check points); an interval whose check shows a limit used beyond ``1 - margin`` is tightened
by four times the excess (its neighbours by the excess) and the profile is solved again.
The output therefore never exceeds a limit between grid points, which a collocation method (limits
at the grid points only, then a spline through the timed grid) does not guarantee. The price is
a duration longer than the continuous optimum by O(1/N).

Solution (reachability analysis, as in Pham & Pham, "A new approach to time-optimal path
parameterization based on reachability analysis", IEEE T-RO 2018): a backward pass computes the
controllable sets ``K_i = [x_lo_i, x_hi_i]`` (the ``x_i`` from which the end state can be reached within
the limits; each step is a two-variable linear programme solved in closed form by intersecting every
lower with every upper bound on ``u``), and a forward pass takes at each interval the largest ``u_i``
that keeps ``x_{i+1}`` in ``K_{i+1}``.

References:
    002 eq. (31) (dynamic model), §21.0.1 eqs. (184)-(187) (time scaling along a fixed path),
    §21.0.4 (minimum time of a single link under a torque bound); 003 ch. 4 (path and timing law).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rc2_planning.multipoint import CubicSpline, as_points
from rc2_planning.timing import ArrayLike, FloatArray, TimingLaw, as_vector

__all__ = [
    "FunctionPath",
    "JointPath",
    "LinePath",
    "PathDynamics",
    "SplinePath",
    "TimeOptimalLaw",
    "ToppModel",
    "path_coefficients",
    "time_optimal",
]

# Relative margin kept below every limit (a fraction of the limit): it covers what the dense check between its
# points cannot see (the curvature of tau(s) between two check points, ~(Delta / check_points)^2 |tau''| / 8,
# below 1e-8 of the limit for the robots here at the default grid) and the float round-off of the solution.
DEFAULT_MARGIN = 1e-7
# |coefficient of u| below this fraction of the largest one in its row type is treated as zero (the row then
# bounds x alone): avoids dividing by a round-off residue.
_ZERO_COEFF = 1e-13
# Numerical slack of the two passes on x = sd^2, relative to the largest x of the problem.
_X_SLACK = 1e-12


class ToppModel(Protocol):
    """What the algorithm needs of a dynamic model (``rc2_control.model.RobotModel`` provides it)."""

    nv: int

    @property
    def effort_limit(self) -> FloatArray: ...

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray: ...

    def gravity(self, q: ArrayLike) -> FloatArray: ...


# ----------------------------------------------------------------------------- paths
class JointPath(ABC):
    """A geometric joint path ``s -> q(s)`` on ``[s_start, s_end]`` with its first two derivatives in s."""

    s_start: float
    s_end: float
    n: int

    @abstractmethod
    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q, q', q'')`` at path coordinates ``s`` (N,), each of shape (N, n)."""


class LinePath(JointPath):
    """Straight joint-space segment ``q(s) = q0 + s (q1 - q0)``, ``s`` in [0, 1]."""

    def __init__(self, q0: ArrayLike, q1: ArrayLike) -> None:
        self.q0 = as_vector(q0, "q0")
        self.n = self.q0.size
        self.q1 = as_vector(q1, "q1", self.n, broadcast=False)
        if np.allclose(self.q0, self.q1, rtol=0.0, atol=1e-15):
            raise ValueError("a path from a point to itself has no length")
        self.s_start, self.s_end = 0.0, 1.0

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        d = self.q1 - self.q0
        q = self.q0 + s[:, None] * d
        return q, np.broadcast_to(d, q.shape).copy(), np.zeros_like(q)


class SplinePath(JointPath):
    """Natural cubic spline through waypoints (k, n); knots at ``knots`` or at cumulative chord length.

    Natural ends (``q'' = 0``) keep ``q'`` non-zero at the ends, so the path can start and stop at rest
    under finite torque.

    References:
        003 Problem 4.4 (cubic spline through points, here with the path coordinate in place of time).
    """

    def __init__(self, waypoints: Sequence[ArrayLike] | FloatArray, knots: ArrayLike | None = None) -> None:
        P = as_points(waypoints)
        if knots is None:
            chord = np.linalg.norm(np.diff(P, axis=0), axis=1)
            if np.any(chord <= 0.0):
                raise ValueError("consecutive waypoints coincide: chord-length knots need distinct points")
            knots = np.concatenate(([0.0], np.cumsum(chord)))
        self._spline = CubicSpline(knots, P, boundary="natural")
        self.n = P.shape[1]
        self.s_start, self.s_end = self._spline.t_start, self._spline.t_end

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self._spline.evaluate(s)


class FunctionPath(JointPath):
    """A path given by a callable ``f(s) -> (q, q', q'')`` (vectorised: s (N,) -> three (N, n) arrays)."""

    def __init__(self, f: Callable[[FloatArray], tuple[FloatArray, FloatArray, FloatArray]], s_start: float,
                 s_end: float) -> None:
        if not (math.isfinite(s_start) and math.isfinite(s_end) and s_end > s_start):
            raise ValueError(f"need finite s_start < s_end, got [{s_start}, {s_end}]")
        self._f = f
        self.s_start, self.s_end = float(s_start), float(s_end)
        q, _, _ = self.evaluate(np.array([self.s_start]))
        self.n = q.shape[1]

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        q, q1, q2 = (np.asarray(v, dtype=np.float64) for v in self._f(np.asarray(s, dtype=np.float64)))
        N = np.asarray(s).size
        out = []
        for name, v in (("q", q), ("q'", q1), ("q''", q2)):
            v2 = v.reshape(N, -1)
            if not np.all(np.isfinite(v2)):
                raise ValueError(f"path callable returned a non-finite {name}")
            out.append(v2)
        return out[0], out[1], out[2]


# ----------------------------------------------------------------------------- dynamics along the path
@dataclass(frozen=True)
class PathDynamics:
    """Coefficients of ``tau = a sdd + b sd^2 + c`` and the path derivatives at points ``s`` (N,).

    Attributes:
        s: (N,) path coordinates. q, dq, ddq: (N, n) q(s), q'(s), q''(s).
        a, b, c: (N, n) torque coefficients [N m per unit of sdd, sd^2, 1].
    """

    s: FloatArray
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    a: FloatArray
    b: FloatArray
    c: FloatArray


def path_coefficients(model: ToppModel, path: JointPath, s: FloatArray) -> PathDynamics:
    """``a = M q'``, ``b = M q'' + C(q, q') q'``, ``c = g`` at ``s`` from three inverse-dynamics calls each.

    ``rnea(q, 0, q') - g = M q'`` and ``rnea(q, q', q'') - g = M q'' + C(q, q') q'`` (002 eq. (31)). The path's
    values are finite float64 arrays of the right size (checked once here), so the model's unchecked fast path
    (``RobotModel.unchecked``) is used when the model has one.
    """
    q, dq, ddq = (np.ascontiguousarray(v, dtype=np.float64) for v in path.evaluate(s))
    N = np.asarray(s).size
    n = getattr(model, "nv", q.shape[1] if q.ndim == 2 else -1)
    for name, v in (("q", q), ("q'", dq), ("q''", ddq)):
        if v.shape != (N, n) or not np.all(np.isfinite(v)):
            raise ValueError(f"path {name} must be finite with shape ({N}, {n}), got {v.shape}")
    fast = getattr(model, "unchecked", None)
    rnea = fast.inverse_dynamics if fast is not None else model.inverse_dynamics
    grav = fast.gravity if fast is not None else model.gravity
    zero = np.zeros(n)
    gs, ra, rb = [], [], []
    for qj, dqj, ddqj in zip(q, dq, ddq):
        gs.append(grav(qj))
        ra.append(rnea(qj, zero, dqj))
        rb.append(rnea(qj, dqj, ddqj))
    c = np.array(gs, dtype=np.float64).reshape(N, n)
    a = np.array(ra, dtype=np.float64).reshape(N, n) - c
    b = np.array(rb, dtype=np.float64).reshape(N, n) - c
    return PathDynamics(np.asarray(s, dtype=np.float64), q, dq, ddq, a, b, c)


# ----------------------------------------------------------------------------- the timed law
class TimeOptimalLaw(TimingLaw):
    """The timed path: constant ``sdd = u_i`` on each grid interval (``x = sd^2`` piecewise linear in s).

    On ``[t_i, t_{i+1}]``: ``s = s_i + sd_i tau + u_i tau^2 / 2``, ``sd = sd_i + u_i tau``, ``sdd = u_i``
    (``tau = t - t_i``), and ``q = q(s)``, ``qd = q' sd``, ``qdd = q' sdd + q'' sd^2`` exactly.

    Attributes:
        path: the joint path. s_grid: (N+1,) grid. x: (N+1,) sd^2 at the grid points. u: (N,) sdd per interval.
        t_grid: (N+1,) time at each grid point [s]. peak_ratio: worst limit use found by the dense check
            (max over limits, joints and checked points of value / limit; <= 1).
        iterations: number of solve-check rounds (1 = no interval needed tightening).
    """

    def __init__(self, path: JointPath, s_grid: FloatArray, x: FloatArray, u: FloatArray, t_start: float = 0.0,
                 peak_ratio: float = float("nan"), iterations: int = 1) -> None:
        self.path = path
        self.n = path.n
        self.s_grid = np.asarray(s_grid, dtype=np.float64)
        self.x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
        self.u = np.asarray(u, dtype=np.float64)
        self.sd = np.sqrt(self.x)
        ds = np.diff(self.s_grid)
        denom = self.sd[:-1] + self.sd[1:]
        if np.any(denom <= 0.0):
            raise ValueError("the path stops inside the motion (sd = 0 at both ends of an interval)")
        dt = 2.0 * ds / denom
        self.t_start = float(t_start)
        self.t_grid = self.t_start + np.concatenate(([0.0], np.cumsum(dt)))
        self.t_end = float(self.t_grid[-1])
        self.peak_ratio = float(peak_ratio)
        self.iterations = int(iterations)

    def breakpoints(self) -> FloatArray:
        """Grid-point times, where ``sdd`` may jump [s]."""
        return self.t_grid[1:-1].copy()

    def path_state(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(s, sd, sdd)`` at times ``t`` (N,) inside ``[t_start, t_end]``."""
        i = np.clip(np.searchsorted(self.t_grid, t, side="right") - 1, 0, self.u.size - 1)
        tau = t - self.t_grid[i]
        u = self.u[i]
        sd = np.maximum(self.sd[i] + u * tau, 0.0)
        s = np.clip(self.s_grid[i] + self.sd[i] * tau + 0.5 * u * tau * tau, self.s_grid[i], self.s_grid[i + 1])
        return s, sd, u

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        s, sd, sdd = self.path_state(t)
        q, dq, ddq = self.path.evaluate(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        return q, qd, qdd


# ----------------------------------------------------------------------------- constraint rows
@dataclass
class _Rows:
    """Two-sided rows ``lo <= A u + B x(s) + C <= hi`` at every evaluation point; (P, m) arrays.

    ``kind`` (m,) names the limit of each row (0 torque, 1 acceleration, 2 velocity) and ``scale`` (m,) its size,
    the unit in which violations and margins are measured.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    lo: FloatArray
    hi: FloatArray
    scale: FloatArray


def _rows(dyn: PathDynamics, effort: FloatArray | None, acceleration: FloatArray | None,
          velocity: FloatArray | None) -> _Rows:
    P, n = dyn.q.shape
    A, B, C, lo, hi, scale = [], [], [], [], [], []
    if effort is not None:
        A.append(dyn.a)
        B.append(dyn.b)
        C.append(dyn.c)
        lo.append(np.broadcast_to(-effort, (P, n)))
        hi.append(np.broadcast_to(effort, (P, n)))
        scale.append(effort)
    if acceleration is not None:
        A.append(dyn.dq)
        B.append(dyn.ddq)
        C.append(np.zeros((P, n)))
        lo.append(np.broadcast_to(-acceleration, (P, n)))
        hi.append(np.broadcast_to(acceleration, (P, n)))
        scale.append(acceleration)
    if velocity is not None:
        A.append(np.zeros((P, n)))
        B.append(dyn.dq**2)
        C.append(np.zeros((P, n)))
        lo.append(np.full((P, n), -np.inf))
        hi.append(np.broadcast_to(velocity**2, (P, n)))
        scale.append(velocity**2)
    if not A:
        raise ValueError("time-optimal timing needs at least one of the effort, acceleration or velocity limits")
    return _Rows(np.hstack(A), np.hstack(B), np.hstack(C), np.hstack(lo), np.hstack(hi), np.concatenate(scale))


def _stage_bounds(rows: _Rows, K: int, ds: FloatArray, margin: FloatArray) -> tuple[FloatArray, ...]:
    """Per interval, every row at every sub-point as bounds on ``v = x_{i+1} - x_i = 2 ds u`` linear in ``x_i``.

    Returns ``(al, bl, au, bu, xlo, xhi)``: ``v >= al + bl x`` (lower rows), ``v <= au + bu x`` (upper rows),
    each (N, (K+1) m), and ``xlo <= x_i <= xhi`` (N,) from the rows without ``u``.
    ``margin`` (N,) is the tightening of each interval in units of ``rows.scale``.
    """
    N = ds.size
    m = rows.A.shape[1]
    theta = np.arange(K + 1, dtype=np.float64) / K  # sub-point positions in the interval
    idx = np.arange(N)[:, None] * K + np.arange(K + 1)[None, :]  # (N, K+1) evaluation-point index
    A = rows.A[idx]  # (N, K+1, m)
    B = rows.B[idx]
    C = rows.C[idx]
    shrink = margin[:, None, None] * rows.scale[None, None, :]
    lo = rows.lo[idx] - C + shrink
    hi = rows.hi[idx] - C - shrink
    # x(s) = x_i + theta v: the row is lo <= (A / (2 ds) + theta B) v + B x_i <= hi
    p = A / (2.0 * ds)[:, None, None] + theta[None, :, None] * B
    r = B
    pmax = np.max(np.abs(p), axis=(0, 1), keepdims=True)
    zero = np.abs(p) <= _ZERO_COEFF * np.maximum(pmax, 1e-300)
    psafe = np.where(zero, 1.0, p)
    with np.errstate(invalid="ignore", over="ignore"):
        a_hi, a_lo = hi / psafe, lo / psafe
        beta = -r / psafe
    pos = p > 0.0
    au = np.where(zero, np.inf, np.where(pos, a_hi, a_lo))
    al = np.where(zero, -np.inf, np.where(pos, a_lo, a_hi))
    bu = np.where(zero, 0.0, beta)
    bl = bu.copy()
    # rows without u: lo <= r x <= hi
    with np.errstate(divide="ignore", invalid="ignore"):
        x_up = np.where(zero & (r > 0), hi / np.where(r > 0, r, 1.0), np.inf)
        x_up = np.minimum(x_up, np.where(zero & (r < 0), lo / np.where(r < 0, r, 1.0), np.inf))
        x_dn = np.where(zero & (r > 0), lo / np.where(r > 0, r, 1.0), -np.inf)
        x_dn = np.maximum(x_dn, np.where(zero & (r < 0), hi / np.where(r < 0, r, 1.0), -np.inf))
    infeasible = zero & (r == 0.0) & ((lo > 0.0) | (hi < 0.0))
    if np.any(infeasible):
        i = int(np.argwhere(infeasible)[0][0])
        raise ValueError(f"a limit is exceeded at rest on the path (interval {i}): gravity alone exceeds the effort "
                         "limit there")
    xhi = np.min(x_up, axis=(1, 2))
    xlo = np.maximum(np.max(x_dn, axis=(1, 2)), 0.0)
    shape = (N, (K + 1) * m)
    return al.reshape(shape), bl.reshape(shape), au.reshape(shape), bu.reshape(shape), xlo, xhi


def _pair_bounds(al: FloatArray, bl: FloatArray, au: FloatArray, bu: FloatArray) -> tuple[FloatArray, FloatArray,
                                                                                           FloatArray]:
    """x-interval where every lower bound on v is below every upper one: ``(bl_j - bu_k) x <= au_k - al_j``.

    Works on (chunk, M) arrays; returns ``(x_min, x_max, ok)`` per row of the chunk (ok False: empty for any x).
    """
    d = bl[:, :, None] - bu[:, None, :]
    with np.errstate(invalid="ignore"):
        e = au[:, None, :] - al[:, :, None]
    e = np.where(np.isnan(e), np.inf, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = e / np.where(d == 0.0, 1.0, d)
    x_max = np.min(np.where(d > 0.0, bound, np.inf), axis=(1, 2))
    x_min = np.max(np.where(d < 0.0, bound, -np.inf), axis=(1, 2))
    ok = ~np.any((d == 0.0) & (e < 0.0), axis=(1, 2))
    return x_min, x_max, ok


def _solve(al: FloatArray, bl: FloatArray, au: FloatArray, bu: FloatArray, xlo: FloatArray, xhi: FloatArray,
           x_start: float, x_end: float, s_grid: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Backward controllable sets and forward greedy pass; returns ``(x, v)`` with ``x`` (N+1,), ``v`` (N,)."""
    N = al.shape[0]
    own_lo = np.empty(N)
    own_hi = np.empty(N)
    chunk = max(1, 200_000 // max(1, al.shape[1] ** 2))
    for c0 in range(0, N, chunk):
        c1 = min(N, c0 + chunk)
        x_min, x_max, ok = _pair_bounds(al[c0:c1], bl[c0:c1], au[c0:c1], bu[c0:c1])
        if not np.all(ok):
            i = c0 + int(np.argmin(ok))
            raise ValueError(f"no admissible motion on the path near s = {s_grid[i]:.6g} (the limits cannot all hold)")
        own_lo[c0:c1] = np.maximum(x_min, xlo[c0:c1])
        own_hi[c0:c1] = np.minimum(x_max, xhi[c0:c1])
    scale = max(1.0, float(np.max(np.where(np.isfinite(own_hi), own_hi, 0.0))), x_start, x_end)
    tol = _X_SLACK * scale
    # Backward pass. With K = [kl, kh] at i+1, x_i must satisfy, for every lower row (v >= al + bl x) against
    # v <= kh - x: (bl + 1) x <= kh - al, and for every upper row (v <= au + bu x) against v >= kl - x:
    # (-1 - bu) x <= au - kl. A row with coefficient d > 0 bounds x from above by rhs / d, d < 0 from below.
    # Each bound is linear in (kh, kl): kh * Wh + kl * Wl + C, precomputed for all stages at once.
    M = al.shape[1]
    d = np.concatenate((bl + 1.0, -1.0 - bu), axis=1)  # (N, 2M)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(d != 0.0, 1.0 / np.where(d != 0.0, d, 1.0), 0.0)
        base = np.concatenate((-al, au), axis=1) * inv  # rhs without kh, kl, over d
    is_lower_row = np.zeros(2 * M, dtype=bool)
    is_lower_row[:M] = True
    wh = np.where(is_lower_row[None, :], inv, 0.0)
    wl = np.where(is_lower_row[None, :], 0.0, -inv)
    up = d > 0.0
    dn = d < 0.0
    # rows that bound x from above (d > 0) or below (d < 0); infinite rhs (inert rows) stay infinite
    Wh_up, Wl_up, C_up = np.where(up, wh, 0.0), np.where(up, wl, 0.0), np.where(up, np.nan_to_num(base, nan=np.inf),
                                                                                np.inf)
    Wh_dn, Wl_dn, C_dn = np.where(dn, wh, 0.0), np.where(dn, wl, 0.0), np.where(dn, np.nan_to_num(base, nan=-np.inf),
                                                                                -np.inf)
    # d == 0 exactly (bl = -1 or bu = -1): the row asks kh - al >= 0 (lower) or au - kl >= 0 (upper), whatever x
    flat = d == 0.0
    flat_stages = np.flatnonzero(np.any(flat, axis=1))
    flat_lo = {int(i): al[i][flat[i, :M]] for i in flat_stages}
    flat_up = {int(i): au[i][flat[i, M:]] for i in flat_stages}
    kl = np.empty(N + 1)
    kh = np.empty(N + 1)
    kl[N] = kh[N] = x_end
    for i in range(N - 1, -1, -1):
        h1, l1 = kh[i + 1], kl[i + 1]
        hi_i = min(own_hi[i], float((h1 * Wh_up[i] + l1 * Wl_up[i] + C_up[i]).min()))
        lo_i = max(own_lo[i], float((h1 * Wh_dn[i] + l1 * Wl_dn[i] + C_dn[i]).max()), 0.0)
        if i in flat_lo and (np.any(flat_lo[i] > h1 + tol) or np.any(flat_up[i] < l1 - tol)):
            lo_i = math.inf
        if lo_i > hi_i + tol:
            raise ValueError(f"the end state cannot be reached within the limits from s = {s_grid[i]:.6g}")
        kl[i], kh[i] = lo_i, max(hi_i, lo_i)
    if not (kl[0] - tol <= x_start <= kh[0] + tol):
        raise ValueError(f"the start speed is not controllable (no motion from it reaches the end within the "
                         f"limits): sd_start^2 = {x_start:.6g} not in [{kl[0]:.6g}, {kh[0]:.6g}]")
    x = np.empty(N + 1)
    v = np.empty(N)
    x[0] = min(max(x_start, kl[0]), kh[0])
    for i in range(N):
        xi = x[i]
        v_hi = min(float((au[i] + bu[i] * xi).min()), kh[i + 1] - xi)
        v_lo = max(float((al[i] + bl[i] * xi).max()), kl[i + 1] - xi)
        vi = v_hi if v_hi >= v_lo else 0.5 * (v_lo + v_hi)  # equal up to round-off when the sets are tight
        xn = min(max(xi + vi, kl[i + 1]), kh[i + 1])
        v[i] = xn - xi
        x[i + 1] = xn
    return x, v


def _check(rows_check: _Rows, N: int, D: int, x: FloatArray, v: FloatArray, ds: FloatArray) -> FloatArray:
    """Worst value / limit use (in units of the row scale, 0 = at the limit) per interval at the check points.

    Adds to the sampled maximum an eighth of the largest second difference between check points (the
    curvature allowance of a smooth function between samples).
    """
    theta = (np.arange(D, dtype=np.float64) + 0.5) / D
    P = rows_check.A.shape[0]
    assert P == N * D
    u = np.repeat(v / (2.0 * ds), D)
    xs = (x[:-1, None] + theta[None, :] * v[:, None]).reshape(-1)
    val = rows_check.A * u[:, None] + rows_check.B * xs[:, None] + rows_check.C
    over = np.maximum(val - rows_check.hi, rows_check.lo - val) / rows_check.scale  # (P, m)
    over = over.reshape(N, D, -1)
    valr = (val / rows_check.scale).reshape(N, D, -1)
    curv = np.zeros((N, valr.shape[2]))
    if D >= 3:
        curv = np.max(np.abs(valr[:, 2:] - 2.0 * valr[:, 1:-1] + valr[:, :-2]), axis=1) / 8.0
    worst = np.max(over, axis=1) + curv
    result: FloatArray = np.max(worst, axis=1)
    return result


def time_optimal(model: ToppModel, path: JointPath, effort_limit: ArrayLike | None = None,
                 velocity_limit: ArrayLike | None = None, acceleration_limit: ArrayLike | None = None,
                 intervals: int = 1000, subdivisions: int = 2, check_points: int = 8,
                 margin: float = DEFAULT_MARGIN, sd_start: float = 0.0, sd_end: float = 0.0,
                 use_effort: bool = True, t_start: float = 0.0, max_rounds: int = 10) -> TimeOptimalLaw:
    """The fastest timing of ``path`` under ``|tau| <= effort_limit``, ``|qd| <= velocity_limit``, ``|qdd| <= ...``.

    Args:
        model: dynamics (``RobotModel``); its ``effort_limit`` is used unless ``effort_limit`` is given.
        path: the joint path (:class:`LinePath`, :class:`SplinePath`, :class:`FunctionPath`).
        effort_limit, velocity_limit, acceleration_limit: per-joint limits (scalar = all joints; None = the
            model's effort limit, no velocity or acceleration limit).
        intervals: number N of grid intervals (uniform in s).
        subdivisions: K; each interval's limits are imposed at K + 1 points of it (ends included).
        check_points: D points per interval where the solved motion is checked between those.
        margin: fraction of each limit kept free (see :data:`DEFAULT_MARGIN`).
        sd_start, sd_end: path speed at the ends (0 = rest to rest).
        use_effort: impose the torque limits (False: kinematic limits only).
        max_rounds: solve-check rounds before giving up.

    Returns:
        A :class:`TimeOptimalLaw` (``duration`` is the minimum time) whose limits hold on every interval.

    Raises:
        ValueError: bad arguments, no admissible motion (gravity exceeds a limit on the path, or the end speeds
            are not reachable), or the dense check still fails after ``max_rounds``.
    """
    n = path.n
    if model.nv != n:
        raise ValueError(f"path has {n} joints, model {model.nv}")
    if intervals < 1 or subdivisions < 1 or check_points < 1:
        raise ValueError("intervals, subdivisions and check_points must be >= 1")
    if not (0.0 <= margin < 0.5):
        raise ValueError(f"margin must be in [0, 0.5), got {margin}")

    def limit(x: ArrayLike | None, name: str) -> FloatArray | None:
        if x is None:
            return None
        arr = as_vector(x, name, n)
        if np.any(arr <= 0.0):
            raise ValueError(f"{name} must be > 0 on every joint, got {arr.tolist()}")
        return arr

    eff = limit(model.effort_limit if effort_limit is None else effort_limit, "effort_limit") if use_effort else None
    vel = limit(velocity_limit, "velocity_limit")
    acc = limit(acceleration_limit, "acceleration_limit")
    for name, val in (("sd_start", sd_start), ("sd_end", sd_end)):
        if not (math.isfinite(val) and val >= 0.0):
            raise ValueError(f"{name} must be finite and >= 0, got {val}")
    N, K, D = int(intervals), int(subdivisions), int(check_points)
    s_grid = np.linspace(path.s_start, path.s_end, N + 1)
    ds = np.diff(s_grid)
    s_eval = np.linspace(path.s_start, path.s_end, N * K + 1)
    rows = _rows(path_coefficients(model, path, s_eval), eff, acc, vel)
    theta = (np.arange(D, dtype=np.float64) + 0.5) / D
    s_check = (s_grid[:-1, None] + theta[None, :] * ds[:, None]).reshape(-1)
    rows_check = _rows(path_coefficients(model, path, s_check), eff, acc, vel)
    tighten = np.full(N, float(margin))
    x0, x1 = float(sd_start) ** 2, float(sd_end) ** 2
    worst = np.zeros(N)
    for rounds in range(1, max_rounds + 1):
        al, bl, au, bu, xlo, xhi = _stage_bounds(rows, K, ds, tighten)
        x, v = _solve(al, bl, au, bu, xlo, xhi, x0, x1, s_grid)
        worst = _check(rows_check, N, D, x, v, ds)
        bad = worst > 0.0
        if not np.any(bad):
            law = TimeOptimalLaw(path, s_grid, x, v / (2.0 * ds), t_start, 1.0 + float(np.max(worst)), rounds)
            return law
        # tighten the failing intervals with room to spare, and their neighbours a little (their profile moves too)
        excess = np.where(bad, worst, 0.0)
        near = np.maximum(np.concatenate(([0.0], excess[:-1])), np.concatenate((excess[1:], [0.0])))
        tighten = tighten + np.where(bad, 4.0 * excess + margin, near)
    raise ValueError(f"the dense limit check still fails after {max_rounds} rounds (worst excess "
                     f"{float(np.max(worst)):.3g} of a limit): use more intervals")
