"""Multi-point trajectories: cubic splines through N points and linear segments with parabolic blends.

References:
    003 ch. 4, Problem 4.4 (cubic spline with continuous acceleration and assigned initial/final
    velocity and acceleration through two virtual points, book system (4.28), Fig. S4.4) and
    Problem 4.6 (interpolating linear polynomials with parabolic blends, Fig. S4.5).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rc2_planning.timing import ArrayLike, FloatArray, TimingLaw, as_vector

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

    def breakpoints(self) -> FloatArray:
        """Interior knots [s]."""
        return self.knots[1:-1].copy()

    def _evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        seg = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, self.knots.size - 2)
        tau = (t - self.knots[seg])[:, None]  # (N, 1)
        c = self.coeffs[seg]  # (N, d+1, n)
        d = c.shape[1]
        q = np.zeros((t.size, self.n))
        qd = np.zeros_like(q)
        qdd = np.zeros_like(q)
        for k in range(d):
            q += c[:, k, :] * tau**k
            if k >= 1:
                qd += k * c[:, k, :] * tau ** (k - 1)
            if k >= 2:
                qdd += k * (k - 1) * c[:, k, :] * tau ** (k - 2)
        return q, qd, qdd


def _cubic_row(tau: float, deriv: int) -> FloatArray:
    """Row vector r with ``r @ [c0, c1, c2, c3]`` = the deriv-th derivative of the cubic at tau."""
    if deriv == 0:
        return np.array([1.0, tau, tau**2, tau**3])
    if deriv == 1:
        return np.array([0.0, 1.0, 2.0 * tau, 3.0 * tau**2])
    return np.array([0.0, 0.0, 2.0, 6.0 * tau])


class CubicSpline(PiecewisePolynomial):
    """Cubic spline through the points ``points[k]`` at ``times[k]`` with continuous acceleration.

    Boundary conditions (``boundary``):

    - ``"natural"``: zero acceleration at both ends (velocities free);
    - ``"clamped"``: assigned initial/final velocities ``v0``, ``v1``;
    - ``"virtual"``: assigned initial/final velocities *and* accelerations ``v0, v1, a0, a1``; as in 003
      Problem 4.4 two virtual knots are added at the middle of the first and last intervals, whose
      positions are free unknowns, so the spline keeps C2 continuity and passes all real points.

    The coefficients come from one linear system over all segments (positions at the real knots,
    continuity of q, qd, qdd at the interior knots, boundary conditions); it is solved once for
    all joints (the matrix depends only on the times).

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
            known: list[int | None] = [0, None, *range(1, k - 1), None, k - 1]
        else:
            knots = t.copy()
            known = list(range(k))
        m = knots.size - 1
        h = np.diff(knots)
        A = np.zeros((4 * m, 4 * m))
        B = np.zeros((4 * m, n))
        row = 0

        def put(seg: int, tau: float, deriv: int, sign: float = 1.0) -> None:
            A[row, 4 * seg: 4 * seg + 4] += sign * _cubic_row(tau, deriv)

        # positions of the real points at both ends of each segment
        for j in range(m):
            for end, knot in ((0.0, j), (h[j], j + 1)):
                idx = known[knot]
                if idx is not None:
                    put(j, float(end), 0)
                    B[row] = P[idx]
                    row += 1
        # continuity at interior knots (position only where the knot is virtual)
        for j in range(1, m):
            derivs = (0, 1, 2) if known[j] is None else (1, 2)
            for dv in derivs:
                put(j - 1, float(h[j - 1]), dv)
                put(j, 0.0, dv, -1.0)
                row += 1
        vel0, vel1 = as_vector(v0, "v0", n), as_vector(v1, "v1", n)
        acc0, acc1 = as_vector(a0, "a0", n), as_vector(a1, "a1", n)
        conds: list[tuple[int, float, int, FloatArray]] = []
        if boundary == "natural":
            conds = [(0, 0.0, 2, np.zeros(n)), (m - 1, float(h[-1]), 2, np.zeros(n))]
        elif boundary == "clamped":
            conds = [(0, 0.0, 1, vel0), (m - 1, float(h[-1]), 1, vel1)]
        else:
            conds = [(0, 0.0, 1, vel0), (0, 0.0, 2, acc0), (m - 1, float(h[-1]), 1, vel1),
                     (m - 1, float(h[-1]), 2, acc1)]
        for seg, tau, dv, value in conds:
            put(seg, tau, dv)
            B[row] = value
            row += 1
        assert row == 4 * m, f"spline system has {row} equations for {4 * m} unknowns"
        sol = np.linalg.solve(A, B)  # (4m, n)
        super().__init__(knots, np.asarray(sol, dtype=np.float64).reshape(m, 4, n))
        self.boundary = boundary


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
