"""Wheeled mobile robots (pure): kinematic models, odometry, wheel saturation and motion control laws.

Postures are ``q = (x, y, theta)`` [m, m, rad] of the unicycle (the midpoint of the wheel axle of a
differential drive, the rear-axle midpoint of a bicycle) in the ``odom`` frame; the inputs are the
driving velocity ``v`` [m/s] and the steering velocity ``omega`` [rad/s]. Laws are objects with
explicit state, picked by name from :data:`MOBILE_LAWS` with a frozen gains dataclass (same style as
the arm laws in :mod:`rc2_control.laws`): ``law.step(t, q, ref) -> (v, omega)``.

Contents, in the order of 003 chapter 11:

- models: :func:`unicycle_rhs`, :func:`bicycle_rhs` (rear- and front-wheel drive), Pfaffian
  constraint matrices and null-space bases (003 Problems 11.1-11.5), the chained form of the
  unicycle (:func:`to_chained`, :func:`from_chained`, :func:`chained_inputs`, :func:`unicycle_inputs`);
- differential-drive wheels: :func:`wheels_to_unicycle`, :func:`unicycle_to_wheels`, and the
  curvature-preserving saturation :func:`saturate_wheel_speeds` (003 Problem 11.7);
- odometric localisation :class:`Odometry`: Euler, 2nd-order Runge-Kutta (003 eq. (11.84)) and the
  exact solution for piecewise-constant inputs (003 Problem 11.17);
- control (003 §11.6): trajectory tracking by approximate linearisation, by nonlinear control and
  by input/output linearisation of a point B at distance b; Cartesian regulation (003 (S11.4)-(S11.5))
  and its backward-motion variant (S11.6); posture regulation in polar coordinates ((11.81)-(11.82));
  tracking in chained form (003 Problem 11.14).

References:
    003 chapter 11 (Mobile Robots) and its solutions; equation numbers in each docstring. Where the
    extracted text is garbled the formulas were derived again; tests/unit/test_mobile.py checks them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from rc2_core.params import param, validate_fields

Vec = NDArray[np.float64]

ODOMETRY_METHODS = ("euler", "runge_kutta", "exact")


def wrap_angle(a: float) -> float:
    """The angle ``a`` [rad] brought into (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)  # in [-pi, pi]
    return math.pi if w == -math.pi else w


def _pose(q: Any, name: str = "q") -> Vec:
    arr = np.asarray(q, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be 3 finite numbers (x, y, theta), got {arr.tolist()}")
    return arr


# ----------------------------------------------------------------------------------------------- models
def unicycle_rhs(q: Vec, v: float, omega: float) -> Vec:
    """Unicycle kinematics qdot = g1(q) v + g2(q) omega (003 eq. (11.13)), q = (x, y, theta)."""
    return np.array([v * math.cos(q[2]), v * math.sin(q[2]), omega])


def bicycle_rhs(q: Vec, v: float, zeta: float, wheelbase: float, drive: str = "rear") -> Vec:
    """Bicycle (car-like) kinematics, q = (x, y, theta, phi), phi = front steering angle [rad].

    ``drive="rear"``: v is the rear-wheel driving velocity, (x, y) the rear-wheel contact point
    (003 eq. (11.19)): xdot = v cos theta, ydot = v sin theta, thetadot = v tan(phi) / l, phidot = zeta.
    ``drive="front"``: v is the front-wheel driving velocity (003 eq. (11.20)):
    xdot = v cos theta cos phi, ydot = v sin theta cos phi, thetadot = v sin(phi) / l, phidot = zeta.

    Args:
        q: (x, y, theta, phi).
        v: driving velocity [m/s]; zeta: steering rate [rad/s]; wheelbase: l [m].
    """
    th, phi = q[2], q[3]
    if drive == "rear":
        return np.array([v * math.cos(th), v * math.sin(th), v * math.tan(phi) / wheelbase, zeta])
    if drive == "front":
        c = math.cos(phi)
        return np.array([v * math.cos(th) * c, v * math.sin(th) * c, v * math.sin(phi) / wheelbase, zeta])
    raise ValueError(f"drive must be 'rear' or 'front', got {drive!r}")


def unicycle_pfaffian(q: Vec) -> Vec:
    """Pure-rolling constraint A^T(q) qdot = 0 of the unicycle, shape (1, 3) (003 eq. (11.10)):
    xdot sin(theta) - ydot cos(theta) = 0."""
    return np.array([[math.sin(q[2]), -math.cos(q[2]), 0.0]])


def unicycle_null_space(q: Vec) -> Vec:
    """Basis G(q) = [g1 g2] of N(A^T(q)) for the unicycle, shape (3, 2) (003 eq. (11.13))."""
    return np.array([[math.cos(q[2]), 0.0], [math.sin(q[2]), 0.0], [0.0, 1.0]])


def bicycle_pfaffian(q: Vec, wheelbase: float) -> Vec:
    """Constraints of the two wheels of a bicycle, q = (x, y, theta, phi), shape (2, 4) (003 eq. (11.17)).

    (x, y) is the rear-wheel contact point; the front wheel sits at (x + l cos theta, y + l sin theta)
    and rolls along theta + phi: rows [sin th, -cos th, 0, 0] and
    [sin(th + phi), -cos(th + phi), -l cos(phi), 0].
    """
    th, phi = q[2], q[3]
    return np.array([[math.sin(th), -math.cos(th), 0.0, 0.0],
                     [math.sin(th + phi), -math.cos(th + phi), -wheelbase * math.cos(phi), 0.0]])


def bicycle_null_space(q: Vec, wheelbase: float, drive: str = "rear") -> Vec:
    """Basis G(q) of N(A^T(q)) of the bicycle, shape (4, 2): the input fields of :func:`bicycle_rhs`."""
    return np.column_stack([bicycle_rhs(q, 1.0, 0.0, wheelbase, drive), [0.0, 0.0, 0.0, 1.0]])


def lie_bracket(f: Callable[[Vec], Vec], g: Callable[[Vec], Vec], q: Vec, h: float = 1e-6) -> Vec:
    """Lie bracket [f, g](q) = (dg/dq) f - (df/dq) g by central differences (003 eq. (11.14), Problem 11.3)."""
    n = q.size
    Jf, Jg = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        Jf[:, i] = (f(q + e) - f(q - e)) / (2 * h)
        Jg[:, i] = (g(q + e) - g(q - e)) / (2 * h)
    return Jg @ f(q) - Jf @ g(q)


def to_chained(q: Vec) -> Vec:
    """Unicycle -> (2,3) chained form coordinates (003 eq. (11.52)).

    z1 = theta, z2 = x cos(theta) + y sin(theta), z3 = x sin(theta) - y cos(theta).
    """
    c, s = math.cos(q[2]), math.sin(q[2])
    return np.array([q[2], q[0] * c + q[1] * s, q[0] * s - q[1] * c])


def from_chained(z: Vec) -> Vec:
    """Inverse of :func:`to_chained`: x = z2 cos z1 + z3 sin z1, y = z2 sin z1 - z3 cos z1, theta = z1."""
    c, s = math.cos(z[0]), math.sin(z[0])
    return np.array([z[1] * c + z[2] * s, z[1] * s - z[2] * c, z[0]])


def chained_inputs(q: Vec, v: float, omega: float) -> tuple[float, float]:
    """Chained-form inputs (v1, v2) of the unicycle inputs (v, omega) (003 eq. (11.53)):
    v1 = omega, v2 = v - z3 omega, so that z1' = v1, z2' = v2, z3' = z2 v1."""
    z3 = to_chained(q)[2]
    return omega, v - z3 * omega


def unicycle_inputs(z: Vec, v1: float, v2: float) -> tuple[float, float]:
    """Inverse of :func:`chained_inputs`: v = v2 + z3 v1, omega = v1."""
    return v2 + z[2] * v1, v1


# ------------------------------------------------------------------------------------ wheels and limits
def wheels_to_unicycle(omega_r: float, omega_l: float, r: float, d: float) -> tuple[float, float]:
    """Wheel speeds [rad/s] -> (v, omega) of a differential drive (003 Problem 11.4):
    v = r (omega_R + omega_L) / 2, omega = r (omega_R - omega_L) / d."""
    return r * (omega_r + omega_l) / 2.0, r * (omega_r - omega_l) / d


def unicycle_to_wheels(v: float, omega: float, r: float, d: float) -> tuple[float, float]:
    """(v, omega) -> wheel speeds (omega_R, omega_L) = ((2v + d omega) / 2r, (2v - d omega) / 2r) (003 Problem 11.7)."""
    return (2.0 * v + d * omega) / (2.0 * r), (2.0 * v - d * omega) / (2.0 * r)


def saturate_wheel_speeds(v: float, omega: float, r: float, d: float, omega_max: float) -> tuple[float, float, float]:
    """Scale (v, omega) together so that |2v +- d omega| / 2r <= omega_max (003 Problem 11.7).

    Scaling both inputs by the same factor keeps the curvature omega / v, so the robot stays on the
    commanded path (only slower); clipping each wheel would change the path.

    Returns:
        (v, omega, scale) with scale in (0, 1]; scale < 1 means the command was saturated.
    """
    wr, wl = unicycle_to_wheels(v, omega, r, d)
    peak = max(abs(wr), abs(wl))
    if peak <= omega_max:
        return v, omega, 1.0
    k = omega_max / peak
    return v * k, omega * k, k


# ------------------------------------------------------------------------------------------ odometry
def odometry_step(q: Vec, ds: float, dtheta: float, method: str) -> Vec:
    """One odometric update from the travelled arc ds = v_k Ts [m] and the rotation dtheta = omega_k Ts [rad].

    - ``euler`` (003 eq. (11.83)): x += ds cos(theta_k), y += ds sin(theta_k);
    - ``runge_kutta`` (003 eq. (11.84)): x += ds cos(theta_k + dtheta/2), y += ds sin(theta_k + dtheta/2);
    - ``exact`` (003 eq. (11.85), Problem 11.17): x += (ds/dtheta)(sin theta_{k+1} - sin theta_k),
      y -= (ds/dtheta)(cos theta_{k+1} - cos theta_k), written here as the Runge-Kutta step times
      sinc(dtheta/2) = sin(dtheta/2)/(dtheta/2), which stays exact and regular as dtheta -> 0;

    and theta += dtheta for all three.
    """
    th = float(q[2])
    if method == "euler":
        dx, dy = ds * math.cos(th), ds * math.sin(th)
    elif method in ("runge_kutta", "exact"):
        mid = th + 0.5 * dtheta
        k = 1.0 if method == "runge_kutta" else float(np.sinc(dtheta / (2.0 * math.pi)))  # np.sinc(x)=sin(pi x)/(pi x)
        dx, dy = k * ds * math.cos(mid), k * ds * math.sin(mid)
    else:
        raise ValueError(f"odometry method must be one of {ODOMETRY_METHODS}, got {method!r}")
    return np.array([q[0] + dx, q[1] + dy, th + dtheta])


class Odometry:
    """Odometric localisation of a differential drive from wheel encoder increments (003 §11.7).

    ``update(dphi_r, dphi_l)`` turns the wheel rotations since the last call [rad] into
    ds = r (dphi_R + dphi_L) / 2 and dtheta = r (dphi_R - dphi_L) / d and applies :func:`odometry_step`.
    theta is kept unwrapped (continuous); :attr:`pose` wraps it.

    Args:
        r: wheel radius [m]; d: distance between the wheel centres [m]; method: one of
        :data:`ODOMETRY_METHODS`; q0: initial posture.
    """

    def __init__(self, r: float, d: float, method: str = "runge_kutta", q0: Any = (0.0, 0.0, 0.0),
                 wheel_noise: float = 0.0) -> None:
        if method not in ODOMETRY_METHODS:
            raise ValueError(f"odometry method must be one of {ODOMETRY_METHODS}, got {method!r}")
        if not (r > 0 and d > 0):
            raise ValueError(f"wheel radius and axle length must be > 0, got r={r}, d={d}")
        self.r, self.d, self.method = float(r), float(d), method
        if not (wheel_noise >= 0 and math.isfinite(wheel_noise)):
            raise ValueError(f"wheel_noise must be finite and >= 0, got {wheel_noise}")
        self.q: Vec = _pose(q0, "q0").copy()
        self.distance = 0.0  # path length travelled [m]
        self.wheel_noise = float(wheel_noise)  # variance of a wheel increment per radian turned [rad^2/rad]
        self.P: Vec = np.zeros((3, 3))  # covariance of (x, y, theta)

    @property
    def pose(self) -> Vec:
        """(x, y, theta) with theta wrapped into (-pi, pi]."""
        return np.array([self.q[0], self.q[1], wrap_angle(float(self.q[2]))])

    def update(self, dphi_r: float, dphi_l: float) -> Vec:
        """Integrate one sampling interval of wheel increments [rad]; returns the new posture (unwrapped)."""
        ds = self.r * (dphi_r + dphi_l) / 2.0
        dth = self.r * (dphi_r - dphi_l) / self.d
        if self.wheel_noise > 0.0:
            self.P = odometry_covariance_step(self.P, self.q, ds, dth, self.r, self.d,
                                              self.wheel_noise * abs(dphi_r), self.wheel_noise * abs(dphi_l))
        self.q = odometry_step(self.q, ds, dth, self.method)
        self.distance += abs(ds)
        return self.q

    def reset(self, q0: Any = (0.0, 0.0, 0.0)) -> None:
        self.q = _pose(q0, "q0").copy()
        self.distance = 0.0
        self.P = np.zeros((3, 3))


def odometry_covariance_step(P: Vec, q: Vec, ds: float, dtheta: float, r: float, d: float,
                             var_r: float, var_l: float) -> Vec:
    """Covariance of (x, y, theta) after one Runge-Kutta odometry step with independent wheel errors.

    P+ = F P F^T + L W L^T with F = d q+ / d q, L = d q+ / d (dphi_R, dphi_L) of 003 eq. (11.84)
    (first-order propagation) and W = diag(var_r, var_l) [rad^2], the variances of the two increments.
    """
    mid = float(q[2]) + 0.5 * dtheta
    c, s = math.cos(mid), math.sin(mid)
    F = np.array([[1.0, 0.0, -ds * s], [0.0, 1.0, ds * c], [0.0, 0.0, 1.0]])
    J = np.array([[c, -0.5 * ds * s], [s, 0.5 * ds * c], [0.0, 1.0]])  # d q+ / d (ds, dtheta)
    B = np.array([[r / 2, r / 2], [r / d, -r / d]])  # d (ds, dtheta) / d (dphi_R, dphi_L)
    L = J @ B
    out: Vec = F @ P @ F.T + L @ np.diag([var_r, var_l]) @ L.T
    return out


# ------------------------------------------------------------------------------------------ control
class MobileReference:
    """Reference of a mobile law at one instant (mutable, updated in place).

    Attributes:
        q: desired posture (x_d, y_d, theta_d) [m, m, rad] (the goal of a regulation law).
        v: desired driving velocity v_d [m/s]; omega: desired steering velocity omega_d [rad/s].
        a: desired driving acceleration [m/s^2]; alpha: desired angular acceleration [rad/s^2]
            (used by no law here, kept for feed-forward extensions).
    """

    __slots__ = ("a", "alpha", "omega", "q", "v")

    def __init__(self, q: Any = (0.0, 0.0, 0.0), v: float = 0.0, omega: float = 0.0) -> None:
        self.q: Vec = _pose(q, "reference posture").copy()
        self.v = float(v)
        self.omega = float(omega)
        self.a = 0.0
        self.alpha = 0.0

    def is_finite(self) -> bool:
        return bool(np.isfinite(self.q).all() and math.isfinite(self.v) and math.isfinite(self.omega))


def tracking_error(q: Vec, ref: MobileReference) -> Vec:
    """Tracking error in the robot frame, e = R^T(theta) (q_d - q) with theta_d - theta wrapped (003 eq. (11.68))."""
    c, s = math.cos(q[2]), math.sin(q[2])
    dx, dy = ref.q[0] - q[0], ref.q[1] - q[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(float(ref.q[2] - q[2]))])


def goal_frame_pose(q: Vec, goal: Vec) -> Vec:
    """The posture q expressed in the goal frame (regulation laws drive this to the origin)."""
    c, s = math.cos(goal[2]), math.sin(goal[2])
    dx, dy = q[0] - goal[0], q[1] - goal[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(float(q[2] - goal[2]))])


class MobileLaw:
    """Base class of the mobile-robot laws (unicycle inputs out).

    Class attributes:
        name: registry name; Gains: frozen gains dataclass; needs_trajectory: True for tracking laws
        (they use ref.v and ref.omega), False for regulation laws (ref.q is the goal posture).
    """

    name: ClassVar[str] = ""
    Gains: ClassVar[type[Any]] = type(None)
    needs_trajectory: ClassVar[bool] = False

    def __init__(self, gains: Any = None) -> None:
        self.gains = self.Gains() if gains is None else gains
        if not isinstance(self.gains, self.Gains):
            raise TypeError(f"law '{self.name}' needs gains of type {self.Gains.__name__}, got {type(gains).__name__}")
        validate_fields(self.gains)

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        """(v [m/s], omega [rad/s]) for the posture q at time t [s] and the reference ref."""
        raise NotImplementedError

    def reset(self) -> None:
        """Forget internal state (none by default)."""


MOBILE_LAWS: dict[str, type[MobileLaw]] = {}
M = TypeVar("M", bound=type[MobileLaw])


def register_mobile(name: str) -> Callable[[M], M]:
    """Class decorator adding a law to :data:`MOBILE_LAWS` (raises ValueError if the name is taken)."""

    def deco(cls: M) -> M:
        if name in MOBILE_LAWS and MOBILE_LAWS[name] is not cls:
            raise ValueError(f"mobile law '{name}' registered twice")
        cls.name = name
        MOBILE_LAWS[name] = cls
        return cls

    return deco


def make_mobile_law(name: str, gains: Any = None) -> MobileLaw:
    """Build the mobile law ``name`` (ValueError for an unknown name, listing the known ones)."""
    if name not in MOBILE_LAWS:
        raise ValueError(f"unknown mobile law '{name}' (known: {', '.join(sorted(MOBILE_LAWS))})")
    return MOBILE_LAWS[name](gains)


@dataclasses.dataclass(frozen=True)
class LinearTrackingGains:
    """Approximate-linearisation gains (003 eq. (11.73)): k1 = k3 = 2 zeta a, k2 = (a^2 - omega_d^2) / v_d."""

    zeta: float = param(0.7, "damping of the closed-loop poles [-]", low=1e-3, high=10.0)
    a: float = param(1.0, "natural frequency of the closed-loop poles [rad/s]", low=1e-3, high=100.0)
    v_min: float = param(0.05, "|v_d| below which k2 uses +-v_min (k2 is singular at v_d = 0) [m/s]",
                         low=1e-6, high=10.0)


def linear_tracking_matrix(k1: float, k2: float, k3: float, v_d: float, omega_d: float) -> Vec:
    """Closed-loop matrix of the linearised tracking error (003 eq. (11.71) with u = -K e, (11.72)).

    edot = [[-k1, omega_d, 0], [-omega_d, 0, v_d], [0, -k2, -k3]] e.
    """
    return np.array([[-k1, omega_d, 0.0], [-omega_d, 0.0, v_d], [0.0, -k2, -k3]])


@register_mobile("tracking_linear")
class LinearTracking(MobileLaw):
    """Trajectory tracking by approximate linearisation (003 eqs. (11.70)-(11.73)).

    v = v_d cos(e3) - u1, omega = omega_d - u2 with u1 = -k1 e1, u2 = -k2 e2 - k3 e3; the gains place
    the poles of the linearised error at -2 zeta a and -zeta a +- j a sqrt(1 - zeta^2).
    """

    Gains = LinearTrackingGains
    needs_trajectory = True

    def gains_at(self, v_d: float, omega_d: float) -> tuple[float, float, float]:
        g = self.gains
        vd = v_d if abs(v_d) >= g.v_min else math.copysign(g.v_min, v_d if v_d != 0 else 1.0)
        k13 = 2.0 * g.zeta * g.a
        return k13, (g.a ** 2 - omega_d ** 2) / vd, k13

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        e = tracking_error(q, ref)
        k1, k2, k3 = self.gains_at(ref.v, ref.omega)
        u1, u2 = -k1 * e[0], -k2 * e[1] - k3 * e[2]
        return ref.v * math.cos(e[2]) - u1, ref.omega - u2


@dataclasses.dataclass(frozen=True)
class NonlinearTrackingGains:
    """Nonlinear tracking gains (003 eq. (11.75)): k1 = k3 = 2 zeta sqrt(omega_d^2 + b v_d^2), k2 = b."""

    zeta: float = param(0.7, "damping [-]", low=1e-3, high=10.0)
    b: float = param(1.0, "gain b of k2 [1/m^2]", low=1e-6, high=1e3)


@register_mobile("tracking_nonlinear")
class NonlinearTracking(MobileLaw):
    """Trajectory tracking by nonlinear control (003 eqs. (11.74)-(11.75)).

    u1 = -k1 e1, u2 = -k2 v_d (sin e3 / e3) e2 - k3 e3, then v = v_d cos e3 - u1, omega = omega_d - u2.
    Around e = 0 its linearisation is :func:`linear_tracking_matrix` with k2 -> k2 v_d, whose poles are
    -2 zeta a, -zeta a +- j a sqrt(1 - zeta^2) with a = sqrt(omega_d^2 + b v_d^2).
    """

    Gains = NonlinearTrackingGains
    needs_trajectory = True

    def gains_at(self, v_d: float, omega_d: float) -> tuple[float, float, float]:
        g = self.gains
        k13 = 2.0 * g.zeta * math.sqrt(omega_d ** 2 + g.b * v_d ** 2)
        return k13, g.b, k13

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        e = tracking_error(q, ref)
        k1, k2, k3 = self.gains_at(ref.v, ref.omega)
        sinc = float(np.sinc(e[2] / math.pi))  # sin(e3)/e3
        u1, u2 = -k1 * e[0], -k2 * ref.v * sinc * e[1] - k3 * e[2]
        return ref.v * math.cos(e[2]) - u1, ref.omega - u2


@dataclasses.dataclass(frozen=True)
class IoTrackingGains:
    """Input/output linearisation gains (003 eqs. (11.76)-(11.77))."""

    b: float = param(0.2, "distance of the point B ahead of the wheel axle [m]", low=1e-4, high=10.0)
    k1: float = param(1.0, "gain on the x error of B [1/s]", low=0.0, high=1e3)
    k2: float = param(1.0, "gain on the y error of B [1/s]", low=0.0, high=1e3)


def point_b(q: Vec, b: float) -> Vec:
    """Point B at distance b along the sagittal axis: (x + b cos theta, y + b sin theta) (003 eq. (11.76))."""
    return np.array([q[0] + b * math.cos(q[2]), q[1] + b * math.sin(q[2])])


@register_mobile("tracking_io")
class IoTracking(MobileLaw):
    """Trajectory tracking by input/output linearisation of the point B (003 eqs. (11.76)-(11.77)).

    y = B(q), ydot = T(theta) (v, omega) with T = [[cos th, -b sin th], [sin th, b cos th]]
    (invertible for b != 0); u_i = ydot_i,d + k_i (y_i,d - y_i) and (v, omega) = T^-1 u make each
    coordinate of B's error decay exactly as exp(-k_i t). The desired B trajectory is the one of the
    reference unicycle: y_d = B(q_d), ydot_d = (v_d cos th_d - b omega_d sin th_d,
    v_d sin th_d + b omega_d cos th_d).
    """

    Gains = IoTrackingGains
    needs_trajectory = True

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        g = self.gains
        b = g.b
        y, yd = point_b(q, b), point_b(ref.q, b)
        cd, sd = math.cos(ref.q[2]), math.sin(ref.q[2])
        ydot_d = (ref.v * cd - b * ref.omega * sd, ref.v * sd + b * ref.omega * cd)
        u1 = ydot_d[0] + g.k1 * (yd[0] - y[0])
        u2 = ydot_d[1] + g.k2 * (yd[1] - y[1])
        c, s = math.cos(q[2]), math.sin(q[2])
        return c * u1 + s * u2, (-s * u1 + c * u2) / b


@dataclasses.dataclass(frozen=True)
class CartesianRegulationGains:
    """Cartesian regulation gains (003 (S11.4)-(S11.5))."""

    k1: float = param(1.0, "driving gain [1/s]", low=1e-6, high=1e3)
    k2: float = param(3.0, "steering gain [1/s]", low=1e-6, high=1e3)


def pointing_error(q: Vec) -> float:
    """gamma = Atan2(y, x) - theta + pi wrapped into (-pi, pi]: angle between n and e_p = -(x, y) (003 §11.6.2)."""
    return wrap_angle(math.atan2(q[1], q[0]) - q[2] + math.pi)


@register_mobile("cartesian_regulation")
class CartesianRegulation(MobileLaw):
    """Cartesian regulation to the goal position (003 (S11.4)-(S11.5), eqs. (11.78)-(11.79)).

    In the goal frame: v = k1 n^T e_p = -k1 (x cos th + y sin th), omega = k2 gamma; the origin is
    always reached in forward motion (the robot first turns towards it). The goal heading is ignored.
    """

    Gains = CartesianRegulationGains
    backward: ClassVar[bool] = False

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        p = goal_frame_pose(q, ref.q)
        g = self.gains
        nep = -(p[0] * math.cos(p[2]) + p[1] * math.sin(p[2]))  # n^T e_p
        if math.hypot(p[0], p[1]) == 0.0:
            return 0.0, 0.0
        gamma = pointing_error(p)
        if self.backward and nep <= 0.0:
            gamma = gamma - math.copysign(math.pi, gamma)  # (S11.6): align with -e_p
        return g.k1 * nep, g.k2 * gamma


@register_mobile("cartesian_regulation_backward")
class CartesianRegulationBackward(CartesianRegulation):
    """Cartesian regulation with backward motion (003 (S11.4), (S11.6)).

    omega = k2 gamma if n^T e_p > 0, else k2 (gamma - sign(gamma) pi): with an obtuse initial pointing
    error the robot aligns with -e_p and reaches the origin moving backward (v < 0).
    """

    backward = True


@dataclasses.dataclass(frozen=True)
class PostureRegulationGains:
    """Posture regulation gains (003 eqs. (11.81)-(11.82))."""

    k1: float = param(1.0, "driving gain [1/s]", low=1e-6, high=1e3)
    k2: float = param(3.0, "steering gain [1/s]", low=1e-6, high=1e3)
    k3: float = param(2.0, "gain on delta [-]", low=0.0, high=1e3)


def polar_coordinates(p: Vec) -> tuple[float, float, float]:
    """(rho, gamma, delta) of a posture p in the goal frame (003 eq. (11.80)):
    rho = |(x, y)|, gamma = Atan2(y, x) - theta + pi, delta = gamma + theta (both wrapped)."""
    gamma = pointing_error(p)
    return math.hypot(p[0], p[1]), gamma, wrap_angle(gamma + p[2])


@register_mobile("posture_regulation")
class PostureRegulation(MobileLaw):
    """Posture regulation in polar coordinates (003 eqs. (11.80)-(11.82)).

    v = k1 rho cos gamma, omega = k2 gamma + k1 (sin gamma cos gamma / gamma)(gamma + k3 delta):
    rho, gamma, delta -> 0, i.e. the goal posture is reached (the Lyapunov argument of 003 §11.6.2).
    """

    Gains = PostureRegulationGains

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        g = self.gains
        rho, gamma, delta = polar_coordinates(goal_frame_pose(q, ref.q))
        if rho == 0.0:
            return 0.0, 0.0
        sinc = float(np.sinc(gamma / math.pi))  # sin(gamma)/gamma
        v = g.k1 * rho * math.cos(gamma)
        omega = g.k2 * gamma + g.k1 * sinc * math.cos(gamma) * (gamma + g.k3 * delta)
        return v, omega


@dataclasses.dataclass(frozen=True)
class ChainedTrackingGains:
    """Chained-form tracking gains (003 Problem 11.14): u1 = -k1 e1, u2 = -k2 e2 - (k3 / v1d) e3."""

    k1: float = param(1.0, "gain on e1 [1/s]", low=1e-6, high=1e3)
    k2: float = param(2.0, "gain on e2 [1/s]", low=1e-6, high=1e3)
    k3: float = param(1.0, "gain on e3 [1/s^2]", low=1e-6, high=1e3)
    v1_min: float = param(0.05, "|v1d| below which v1d is taken as +-v1_min (singular at 0) [rad/s]",
                          low=1e-6, high=10.0)


@register_mobile("tracking_chained")
class ChainedTracking(MobileLaw):
    """Tracking in chained form with the linearised error dynamics of 003 Problem 11.14.

    z = :func:`to_chained`(q), e = z_d - z, (v1, v2) = (v1d - u1, v2d - u2) with u1 = -k1 e1,
    u2 = -k2 e2 - (k3 / v1d) e3; linearised: edot = [[-k1, 0, 0], [0, -k2, -k3/v1d], [-k1 z2d, v1d, 0]] e,
    block-triangular with poles -k1 and the roots of s^2 + k2 s + k3. Inputs back to (v, omega) with
    :func:`unicycle_inputs`.
    """

    Gains = ChainedTrackingGains
    needs_trajectory = True

    def step(self, t: float, q: Vec, ref: MobileReference) -> tuple[float, float]:
        g = self.gains
        z, zd = to_chained(q), to_chained(ref.q)
        v1d, v2d = chained_inputs(ref.q, ref.v, ref.omega)
        e = zd - z
        e[0] = wrap_angle(float(e[0]))
        v1s = v1d if abs(v1d) >= g.v1_min else math.copysign(g.v1_min, v1d if v1d != 0 else 1.0)
        u1 = -g.k1 * e[0]
        u2 = -g.k2 * e[1] - g.k3 / v1s * e[2]
        return unicycle_inputs(z, v1d - u1, v2d - u2)


class PathReference:
    """A timed reference path (postures at given times) turned into a :class:`MobileReference` at any t.

    Between samples j and j+1 the posture is interpolated linearly (theta unwrapped) and the
    reference inputs are those of the chord: v_d = (dx cos th_m + dy sin th_m) / dt, omega_d = dth / dt,
    th_m the mid heading (second-order accurate at the mid-time for a smooth path). Before the first
    sample the first posture is held, after the last one the last posture, both with zero inputs.

    Args:
        t: sample times [s], strictly increasing, shape (N,), N >= 1.
        q: postures, shape (N, 3).

    Raises:
        ValueError: wrong shapes, non-finite values or times not strictly increasing.
    """

    def __init__(self, t: Any, q: Any) -> None:
        t_arr = np.asarray(t, dtype=float).reshape(-1)
        q_arr = np.asarray(q, dtype=float)
        if t_arr.size < 1 or q_arr.shape != (t_arr.size, 3):
            raise ValueError(f"a path needs N >= 1 times and N x 3 postures, got {t_arr.shape} and {q_arr.shape}")
        if not (np.isfinite(t_arr).all() and np.isfinite(q_arr).all()):
            raise ValueError("a path must be finite")
        if np.any(np.diff(t_arr) <= 0):
            raise ValueError("path times must be strictly increasing")
        self.t = t_arr
        self.q = q_arr.copy()
        self.q[:, 2] = np.unwrap(self.q[:, 2])

    @property
    def end_time(self) -> float:
        return float(self.t[-1])

    @property
    def final(self) -> Vec:
        return np.array([self.q[-1, 0], self.q[-1, 1], wrap_angle(float(self.q[-1, 2]))])

    def at(self, t: float, ref: MobileReference) -> bool:
        """Write the reference at time t into ref; returns False outside [t_0, t_N) (posture held, inputs 0)."""
        if t < self.t[0] or t >= self.t[-1] or self.t.size == 1:
            ref.q[:] = self.q[0] if t < self.t[0] else self.q[-1]
            ref.v = ref.omega = 0.0
            return False
        j = int(np.searchsorted(self.t, t, side="right")) - 1
        dt = self.t[j + 1] - self.t[j]
        a = (t - self.t[j]) / dt
        dq = self.q[j + 1] - self.q[j]
        ref.q[:] = self.q[j] + a * dq
        thm = float(self.q[j, 2] + 0.5 * dq[2])
        ref.v = float((dq[0] * math.cos(thm) + dq[1] * math.sin(thm)) / dt)
        ref.omega = float(dq[2] / dt)
        return True
