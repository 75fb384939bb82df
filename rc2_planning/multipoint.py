"""Multi-point trajectories: cubic splines through N points and linear segments with parabolic blends.

References:
    003 ch. 4, Problem 4.4 (cubic spline with continuous acceleration and assigned initial/final
    velocity and acceleration through two virtual points, book system (4.28), Fig. S4.4) and
    Problem 4.6 (interpolating linear polynomials with parabolic blends, Fig. S4.5).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from rc2_planning.timing import ArrayLike, FloatArray, TimingLaw, as_vector

_BLOCK = 1024  # samples per block of a cubic evaluation
_COMPILED_FROM = 4096  # from this many samples on, a cubic evaluation goes through scipy's PPoly

__all__ = ["CubicSpline", "ParabolicBlend", "PiecewisePolynomial", "as_points", "as_times"]


def as_times(times: ArrayLike, k: int | None = None) -> FloatArray:
    """Strictly increasing finite knot times (k,) [s].

    Raises:
        ValueError: not finite, not increasing, or the wrong count.
    """
    t = as_vector(times, "times")
    if k is not None and t.size != k:
        raise ValueError(f"{t.size} times given for {k} points")
    if t.size < 2:
        raise ValueError(f"at least two knot times are needed, got {t.size}")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"times must be strictly increasing, got {t.tolist()}")
    return t


def as_points(points: Sequence[ArrayLike] | FloatArray) -> FloatArray:
    """Waypoints as a finite array (k, n); a 1-D input is k scalar points (k, 1)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2 or p.shape[0] < 2:
        raise ValueError(f"need at least two waypoints of shape (n,), got array of shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("waypoints must be finite")
    return p.astype(np.float64)


class PiecewisePolynomial(TimingLaw):
    """Piecewise polynomial in local time: on ``[knots[j], knots[j+1]]``, ``q = sum_k c[j, k] (t - knots[j])^k``.

    Args:
        knots: increasing times (m+1,) [s].
        coeffs: shape (m, d+1, n), ascending powers, one block per segment.
    """

    def __init__(self, knots: FloatArray, coeffs: FloatArray) -> None:
        self.knots = as_times(knots)
        c = np.asarray(coeffs, dtype=np.float64)
        if c.ndim != 3 or c.shape[0] != self.knots.size - 1:
            raise ValueError(f"coeffs must have shape (m, d+1, n) with m = {self.knots.size - 1}, got {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("piecewise polynomial coefficients must be finite (ill-posed knots?)")
        self.coeffs = c
        self.n = c.shape[2]
        self.t_start = float(self.knots[0])
        self.t_end = float(self.knots[-1])
        # per power k: the coefficients of q, qd and qdd side by side, (d+1, m, 3n) contiguous, so that an
        # evaluation is one gather per power and a Horner recurrence over (N, 3n)
        m, d, n = c.shape
        k = np.arange(d, dtype=np.float64)
        stacked = np.zeros((d, m, 3 * n))
        stacked[:, :, :n] = c.transpose(1, 0, 2)
        if d > 1:
            stacked[: d - 1, :, n: 2 * n] = (c[:, 1:, :] * k[None, 1:, None]).transpose(1, 0, 2)
        if d > 2:
            stacked[: d - 2, :, 2 * n:] = (c[:, 2:, :] * (k[2:] * k[1:-1])[None, :, None]).transpose(1, 0, 2)
        self._stacked = stacked
        self._by_power = np.ascontiguousarray(c.transpose(1, 0, 2))  # (d+1, m, n)

    def breakpoints(self) -> FloatArray:
        """Interior knots [s]."""
        return self.knots[1:-1].copy()

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        if self.coeffs.shape[1] == 4 and t.size > _COMPILED_FROM:
            # long time arrays: SciPy's compiled piecewise-polynomial evaluation of these same coefficients
            # (no (N, n) temporaries; right-continuous at the knots like the blocks below)
            from scipy.interpolate import PPoly

            pp = PPoly.construct_fast(self._by_power[::-1], self.knots)
            return pp(t), pp(t, 1), pp(t, 2)
        if self.coeffs.shape[1] == 4:  # cubic segments
            q, qd, qdd = (np.empty((t.size, self.n)) for _ in range(3))
            # blocks small enough that every temporary stays in the cache (at 10^4 samples this halves the time)
            for i in range(0, t.size, _BLOCK):
                j = min(i + _BLOCK, t.size)
                self._cubic_block(t[i:j], q[i:j], qd[i:j], qdd[i:j])
            return q, qd, qdd
        seg = np.searchsorted(self.knots, t, side="right") - 1
        np.clip(seg, 0, self.knots.size - 2, out=seg)
        tau = (t - self.knots[seg])[:, None]  # (N, 1)
        st = self._stacked
        out = st[-1].take(seg, axis=0)  # (N, 3n), Horner from the highest power
        for k in range(st.shape[0] - 2, -1, -1):
            out *= tau
            out += st[k].take(seg, axis=0)
        n = self.n
        return out[:, :n], out[:, n: 2 * n], out[:, 2 * n:]

    def _cubic_block(self, t: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> None:
        """q, qd, qdd of cubic segments at times ``t`` into the given (N, n) arrays: one gather per power
        of the segment coefficients, Horner terms shared by the three."""
        seg = np.searchsorted(self.knots, t, side="right") - 1
        np.clip(seg, 0, self.knots.size - 2, out=seg)
        tau = (t - self.knots[seg])[:, None]  # (N, 1)
        c0, c1, c2, c3 = (self._by_power[k].take(seg, axis=0) for k in range(4))  # each (N, n), contiguous
        a = c3
        a *= tau  # c3 tau
        c2 *= 2.0
        np.multiply(a, 6.0, out=qdd)
        qdd += c2  # 6 c3 tau + 2 c2
        np.multiply(a, 3.0, out=qd)
        qd += c2
        qd *= tau
        qd += c1  # (3 c3 tau + 2 c2) tau + c1
        c2 *= 0.5
        a += c2
        a *= tau
        a += c1
        a *= tau
        np.add(a, c0, out=q)  # ((c3 tau + c2) tau + c1) tau + c0


class CubicSpline(PiecewisePolynomial):
    """Cubic spline through the points ``points[k]`` at ``times[k]`` with continuous acceleration.

    Boundary conditions (``boundary``):

    - ``"natural"``: zero acceleration at both ends (velocities free);
    - ``"clamped"``: assigned initial/final velocities ``v0``, ``v1``;
    - ``"virtual"``: assigned initial/final velocities *and* accelerations ``v0, v1, a0, a1``; as in 003
      Problem 4.4 two virtual knots are added at the middle of the first and last intervals, whose
      positions are free unknowns, so the spline keeps C2 continuity and passes all real points.

    The knot positions and velocities come from one banded linear system (waypoint positions, continuity
    of the acceleration at the interior knots, boundary conditions; see :func:`_spline_knot_values`),
    solved once for all joints (the matrix depends only on the times) in time linear in the number of
    knots; each segment is then the cubic Hermite interpolant of its end values, so position and
    velocity are continuous by construction.

    Args:
        times: knot times (k,) [s], strictly increasing.
        points: positions (k, n) (or (k,) for one joint).
        boundary: ``"natural"``, ``"clamped"`` or ``"virtual"``.
        v0, v1, a0, a1: boundary velocities/accelerations (scalars or (n,)); defaults rest.

    References:
        003 Problem 4.4 (eqs. (S4.1)-(S4.4), system (4.28)); 001 (joint-space cubic splines).
    """

    def __init__(self, times: ArrayLike, points: Sequence[ArrayLike] | FloatArray, boundary: str = "virtual",
                 v0: ArrayLike = 0.0, v1: ArrayLike = 0.0, a0: ArrayLike = 0.0, a1: ArrayLike = 0.0) -> None:
        P = as_points(points)
        k, n = P.shape
        t = as_times(times, k)
        if boundary not in ("natural", "clamped", "virtual"):
            raise ValueError(f"boundary must be natural, clamped or virtual, got {boundary!r}")
        self.waypoint_times = t
        self.waypoints = P
        if boundary == "virtual":
            first, last = 0.5 * (t[0] + t[1]), 0.5 * (t[-2] + t[-1])
            knots = np.concatenate(([t[0], first], t[1:-1], [last, t[-1]]))
            known = np.ones(knots.size, dtype=bool)
            known[[1, -2]] = False  # the virtual knots: positions are unknowns
        else:
            knots = t.copy()
            known = np.ones(knots.size, dtype=bool)
        vel0, vel1 = as_vector(v0, "v0", n), as_vector(v1, "v1", n)
        acc0, acc1 = as_vector(a0, "a0", n), as_vector(a1, "a1", n)
        pos, vel = _spline_knot_values(knots, known, P, boundary, (vel0, vel1), (acc0, acc1))
        h = np.diff(knots)[:, None]
        dp = np.diff(pos, axis=0)
        # each segment is the cubic Hermite interpolant of its end positions and velocities
        coeffs = np.stack([pos[:-1], vel[:-1], (3.0 * dp / h - 2.0 * vel[:-1] - vel[1:]) / h,
                           (-2.0 * dp / h + vel[:-1] + vel[1:]) / (h * h)], axis=1)  # (m, 4, n)
        super().__init__(knots, coeffs)
        self.boundary = boundary


def _knot_velocities(h: FloatArray, P: FloatArray, boundary: str, vel: tuple[FloatArray, FloatArray]) -> FloatArray:
    """Knot velocities (m+1, n) of the C2 spline through ``P`` at every knot: the tridiagonal system of
    :func:`_spline_knot_values` with all positions known (natural: ``2 v_0 + v_1 = 3 (p_1 - p_0) / h_0``
    and its mirror at the end; clamped: the end velocities given)."""
    from scipy.linalg.lapack import dgtsv

    m = h.size
    inv = 1.0 / h
    slope = (P[1:] - P[:-1]) * inv[:, None]  # (m, n) chord slopes
    diag = np.empty(m + 1)
    lower = np.empty(m)  # sub-diagonal: row j+1, column j
    upper = np.empty(m)  # super-diagonal: row j, column j+1
    rhs = np.empty((m + 1, P.shape[1]))
    diag[1:-1] = 2.0 * (inv[:-1] + inv[1:])
    lower[:-1] = inv[:-1]
    upper[1:] = inv[1:]
    rhs[1:-1] = 3.0 * (slope[:-1] * inv[:-1, None] + slope[1:] * inv[1:, None])
    if boundary == "natural":
        diag[0], upper[0], rhs[0] = 2.0, 1.0, 3.0 * slope[0]
        diag[-1], lower[-1], rhs[-1] = 2.0, 1.0, 3.0 * slope[-1]
    else:
        diag[0], upper[0], rhs[0] = 1.0, 0.0, vel[0]
        diag[-1], lower[-1], rhs[-1] = 1.0, 0.0, vel[1]
    _, _, _, x, info = dgtsv(lower, diag, upper, rhs, overwrite_dl=1, overwrite_d=1, overwrite_du=1, overwrite_b=1)
    if info != 0:
        raise ValueError(f"cubic spline system is singular (LAPACK dgtsv info {info})")
    return np.asarray(x, dtype=np.float64)


def _spline_knot_values(knots: FloatArray, known: npt.NDArray[np.bool_], P: FloatArray, boundary: str,
                        vel: tuple[FloatArray, FloatArray], acc: tuple[FloatArray, FloatArray]
                        ) -> tuple[FloatArray, FloatArray]:
    """Positions and velocities (m+1, n) at the knots of the C2 cubic spline (one banded solve for all joints).

    Unknowns per knot j: position p_j (fixed to the next waypoint where ``known[j]``, free at a virtual
    knot) and velocity v_j. Equations: the waypoint positions; continuity of the acceleration at every
    interior knot, which for Hermite segments of lengths h reads ``v_{j-1}/h_{j-1} + 2 v_j (1/h_{j-1} + 1/h_j)
    + v_{j+1}/h_j = 3 (p_j - p_{j-1})/h_{j-1}^2 + 3 (p_{j+1} - p_j)/h_j^2``;
    at both ends the boundary conditions (natural: zero acceleration; clamped: velocity; virtual:
    velocity and acceleration, 003 Problem 4.4). Ordered knot by knot the matrix is banded (bandwidth
    at most 5), so the cost is linear in the number of knots.
    """
    m = knots.size - 1
    n = P.shape[1]
    h = knots[1:] - knots[:-1]
    if boundary != "virtual":
        return P, _knot_velocities(h, P, boundary, vel)
    from scipy.linalg import solve_banded

    R = 2 * (m + 1)  # unknowns: column 2j = p_j, column 2j + 1 = v_j
    # equations knot by knot: its waypoint position (if real), then the acceleration continuity (interior)
    # or the end velocity and acceleration (first and last knot)
    n_rows = known.astype(np.int64)
    n_rows[1:-1] += 1
    n_rows[[0, -1]] += 2
    first_row = np.concatenate(([0], np.cumsum(n_rows)[:-1]))
    assert int(n_rows.sum()) == R, f"spline system has {int(n_rows.sum())} equations for {R} unknowns"
    B = np.zeros((R, n))
    ri: list[npt.NDArray[Any]] = []
    ci: list[npt.NDArray[Any]] = []
    vi: list[npt.NDArray[Any]] = []
    kj = np.flatnonzero(known)  # waypoint positions p_j = P[i]
    ri.append(first_row[kj])
    ci.append(2 * kj)
    vi.append(np.ones(kj.size))
    B[first_row[kj]] = P
    j = np.arange(1, m)  # acceleration continuity at the interior knots
    r = first_row[j] + known[j]
    hl, hr = h[j - 1], h[j]
    for col, val in ((2 * (j - 1), 3.0 / hl**2), (2 * j, 3.0 / hr**2 - 3.0 / hl**2), (2 * (j + 1), -3.0 / hr**2),
                     (2 * (j - 1) + 1, 1.0 / hl), (2 * j + 1, 2.0 / hl + 2.0 / hr), (2 * (j + 1) + 1, 1.0 / hr)):
        ri.append(r)
        ci.append(col)
        vi.append(val)
    h0, h1 = float(h[0]), float(h[-1])
    r0, r1 = int(first_row[0]) + 1, int(first_row[m]) + 1
    ends: list[tuple[int, int, float]] = [
        (r0, 1, 1.0),  # v_0 = v0
        # qdd(t_0) of the first segment = a0
        (r0 + 1, 0, -6.0 / h0**2), (r0 + 1, 2, 6.0 / h0**2), (r0 + 1, 1, -4.0 / h0), (r0 + 1, 3, -2.0 / h0),
        (r1, 2 * m + 1, 1.0),  # v_m = v1
        # qdd(t_m) of the last segment = a1
        (r1 + 1, 2 * (m - 1), 6.0 / h1**2), (r1 + 1, 2 * m, -6.0 / h1**2), (r1 + 1, 2 * (m - 1) + 1, 2.0 / h1),
        (r1 + 1, 2 * m + 1, 4.0 / h1)]
    B[r0], B[r0 + 1], B[r1], B[r1 + 1] = vel[0], acc[0], vel[1], acc[1]
    e = np.array(ends)
    ri.append(e[:, 0].astype(np.int64))
    ci.append(e[:, 1].astype(np.int64))
    vi.append(e[:, 2])
    rr, cc, vv = np.concatenate(ri), np.concatenate(ci), np.concatenate(vi)
    lower, upper = int(max(0, (rr - cc).max())), int(max(0, (cc - rr).max()))
    ab = np.zeros((lower + upper + 1, R))
    ab[upper + rr - cc, cc] = vv  # every (equation, unknown) pair appears once
    x = solve_banded((lower, upper), ab, B, check_finite=False)  # (R, n)
    return np.asarray(x[0::2], dtype=np.float64), np.asarray(x[1::2], dtype=np.float64)


class ParabolicBlend(PiecewisePolynomial):
    """Linear segments between waypoints joined by parabolic blends of given durations.

    Segment k -> k+1 has constant velocity ``(q_{k+1} - q_k) / (t_{k+1} - t_k)``; around each knot
    ``t_k`` a blend of duration ``dt_k`` (centred at t_k) changes the velocity with constant
    acceleration, from rest at the first point and to rest at the last. The motion therefore runs over
    ``[t_1 - dt_1/2, t_N + dt_N/2]``, starts at q_1 and ends at q_N exactly; interior points are
    passed at the distance ``|qd_{k,k+1} - qd_{k-1,k}| dt_k / 8`` (the blend cuts the corner; 003 gives
    ``b_k0 = q_k + (qd_{k,k+1} - qd_{k-1,k}) dt_k / 8``).

    Args:
        times: knot times (k,) [s].
        points: positions (k, n).
        blend_times: blend durations (k,) or one for all [s], > 0; blends must not overlap.

    References:
        003 Problem 4.6 (Fig. S4.5, blend coefficients b_k0, blend durations 0.2 s).
    """

    def __init__(self, times: ArrayLike, points: Sequence[ArrayLike] | FloatArray,
                 blend_times: ArrayLike) -> None:
        P = as_points(points)
        k, n = P.shape
        t = as_times(times, k)
        dtb = as_vector(blend_times, "blend_times", k)
        if np.any(dtb <= 0.0):
            raise ValueError(f"blend_times must be > 0, got {dtb.tolist()}")
        gaps = np.diff(t) - 0.5 * (dtb[:-1] + dtb[1:])
        if np.any(gaps < -1e-12):
            j = int(np.argmin(gaps))
            raise ValueError(f"blends around t={t[j]:.6g} and t={t[j + 1]:.6g} overlap: the interval "
                             f"{t[j + 1] - t[j]:.6g} s must be >= half the sum of their durations "
                             f"{0.5 * (dtb[j] + dtb[j + 1]):.6g} s")
        self.waypoint_times = t
        self.waypoints = P
        self.blend_times = dtb
        vel = np.vstack([np.zeros(n), np.diff(P, axis=0) / np.diff(t)[:, None], np.zeros(n)])  # (k+1, n)
        knots: list[float] = []
        coeffs: list[FloatArray] = []
        for j in range(k):
            t_in, t_out = t[j] - 0.5 * dtb[j], t[j] + 0.5 * dtb[j]
            v_in, v_out = vel[j], vel[j + 1]
            acc = (v_out - v_in) / dtb[j]
            # position at blend entry = on the incoming straight line (or at rest at q_0)
            q_in = P[j] - v_in * 0.5 * dtb[j]
            knots.append(float(t_in))
            coeffs.append(np.stack([q_in, v_in, 0.5 * acc]))
            if j < k - 1:
                seg_start = t_out
                seg_end = t[j + 1] - 0.5 * dtb[j + 1]
                if seg_end - seg_start > 1e-12:
                    knots.append(float(seg_start))
                    coeffs.append(np.stack([P[j] + v_out * 0.5 * dtb[j], v_out, np.zeros(n)]))
        knots.append(float(t[-1] + 0.5 * dtb[-1]))
        super().__init__(np.array(knots), np.array(coeffs))
