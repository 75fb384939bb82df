"""The control-law interface shared by every law of rc2 (pure: numpy + the dynamic model).

A law is a small object with explicit state. The controller node builds it once from the model the
controller *believes* (which may differ from the simulated robot) and a frozen gains dataclass,
then calls :meth:`Law.step` once per received state with the sim time of that state:

    law = LAWS["pd_gravity"](model, PdGains(kp=(100.0,), kd=(20.0,)))
    tau = law.step(t, q, qd, ref)

``command_mode`` says what ``step`` returns: ``"torque"`` (joint torques [N m]) or ``"velocity"``
(joint velocity commands [rad/s], the kinematic laws). Gains given as 1-element tuples apply to
every joint (see :func:`per_joint`).

References:
    002 sections 8-15 (control laws, eq. numbers in each law's docstring).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from rc2_core.params import validate_fields

if TYPE_CHECKING:
    from rc2_control.model import RobotModel

Vec = NDArray[np.float64]


class Reference:
    """What the controller wants at one instant (mutable, updated in place by the node).

    Attributes:
        q: desired joint positions, shape (n,) [rad or m].
        qd: desired joint velocities, shape (n,).
        qdd: desired joint accelerations, shape (n,).
        tau_ff: optional feed-forward torque from the trajectory, shape (n,) (``None`` = absent).
        x: optional desired end-effector position in the world frame, shape (3,) [m].
        xd: desired end-effector linear velocity, shape (3,) [m/s] (zeros for a set-point).
        xdd: desired end-effector linear acceleration, shape (3,) [m/s^2].
        residual: latest collision residual r (estimate of the external joint torque), shape (n,),
            used by reaction laws; zeros when none is known.
        wrench: optional latest force/torque sensor reading, shape (6,) [fx, fy, fz, mx, my, mz]
            [N, N m] in the sensor frame: the wrench the environment exerts on the robot (``None`` =
            no measurement), used by the interaction laws (rc2_control.laws.interaction).
        rot: optional desired end-effector orientation, rotation matrix (3, 3) in the world frame
            (the 6-D pose laws; ``None`` = hold the orientation of the first state).
        w: desired end-effector angular velocity, shape (3,) [rad/s], world frame.
        wd: desired end-effector angular acceleration, shape (3,) [rad/s^2], world frame.
    """

    __slots__ = ("q", "qd", "qdd", "residual", "rot", "tau_ff", "w", "wd", "wrench", "x", "xd", "xdd")

    def __init__(self, n: int) -> None:
        self.q: Vec = np.zeros(n)
        self.qd: Vec = np.zeros(n)
        self.qdd: Vec = np.zeros(n)
        self.tau_ff: Vec | None = None
        self.x: Vec | None = None
        self.xd: Vec = np.zeros(3)
        self.xdd: Vec = np.zeros(3)
        self.residual: Vec = np.zeros(n)
        self.wrench: Vec | None = None
        self.rot: Vec | None = None
        self.w: Vec = np.zeros(3)
        self.wd: Vec = np.zeros(3)

    @classmethod
    def hold(cls, q: Sequence[float] | Vec) -> Reference:
        """A constant joint set-point ``q`` (zero desired velocity and acceleration)."""
        arr = np.asarray(q, dtype=float)
        ref = cls(arr.shape[0])
        ref.q[:] = arr
        return ref

    def set_joint(self, q: Vec, qd: Vec | None = None, qdd: Vec | None = None) -> None:
        """Overwrite the joint reference in place (``None`` -> zeros)."""
        self.q[:] = q
        if qd is None:
            self.qd.fill(0.0)
        else:
            self.qd[:] = qd
        if qdd is None:
            self.qdd.fill(0.0)
        else:
            self.qdd[:] = qdd

    def is_finite(self) -> bool:
        """True when every present field is finite (a NaN reference must never reach a law)."""
        ok = bool(np.isfinite(self.q).all() and np.isfinite(self.qd).all() and np.isfinite(self.qdd).all())
        if self.tau_ff is not None:
            ok = ok and bool(np.isfinite(self.tau_ff).all())
        if self.x is not None:
            ok = ok and bool(np.isfinite(self.x).all() and np.isfinite(self.xd).all() and np.isfinite(self.xdd).all())
        if self.wrench is not None:
            ok = ok and bool(np.isfinite(self.wrench).all())
        if self.rot is not None:
            ok = ok and bool(np.isfinite(self.rot).all() and np.isfinite(self.w).all() and np.isfinite(self.wd).all())
        return ok


@dataclasses.dataclass(frozen=True)
class NoGains:
    """Gains of a law that has none."""


class Law:
    """Base class of every control law.

    Subclasses set the class attributes and implement :meth:`step` (and :meth:`reset` when they
    hold state). ``step`` must not allocate more than it needs, log or do I/O: it runs at 1 kHz.

    Class attributes:
        name: registry name (set by :func:`register`).
        command_mode: ``"torque"`` or ``"velocity"``.
        Gains: the frozen gains dataclass (fields made with ``rc2_core.params.param``).
        cartesian: True if the law regulates/tracks ``ref.x`` (the node then needs a Cartesian
            reference and publishes ``controller/ee_pose``).
        needs_trajectory: True if the law is a tracking law (it uses qd/qdd of the reference).

    Attributes:
        model: the believed dynamic model.
        gains: the gains instance.
        n: number of joints.
        feedforward: model-based part of the last command, shape (n,) (published on
            ``controller/reference``); zeros for laws without one.
    """

    name: ClassVar[str] = ""
    command_mode: ClassVar[str] = "torque"
    Gains: ClassVar[type[Any]] = NoGains
    cartesian: ClassVar[bool] = False
    needs_trajectory: ClassVar[bool] = False

    def __init__(self, model: RobotModel, gains: Any = None) -> None:
        self.model = model
        self.gains = self.Gains() if gains is None else gains
        if not isinstance(self.gains, self.Gains):
            raise TypeError(f"law '{self.name}' needs gains of type {self.Gains.__name__}, got {type(gains).__name__}")
        validate_fields(self.gains)
        self.n = int(model.nv)
        self.feedforward: Vec = np.zeros(self.n)
        self.fv: Vec = np.zeros(self.n)  # believed viscous friction [N m s/rad], used by model-based laws

    def set_friction(self, fv: Sequence[float] | Vec) -> None:
        """Set the believed viscous friction coefficients, shape (n,) [N m s/rad or N s/m]."""
        arr = np.asarray(fv, dtype=float)
        if arr.shape != (self.n,) or not np.isfinite(arr).all() or (arr < 0).any():
            raise ValueError(f"viscous friction: expected {self.n} finite values >= 0, got {arr.tolist()}")
        self.fv[:] = arr

    def step(self, t: float, q: Vec, qd: Vec, ref: Reference) -> Vec:
        """Command for the state (q, qd) at sim time ``t`` [s].

        Args:
            t: sim time of the state [s] (the state's header stamp).
            q: joint positions, shape (n,).
            qd: joint velocities, shape (n,).
            ref: the reference at ``t``.

        Returns:
            Joint torques [N m] (``command_mode == "torque"``) or joint velocities [rad/s], shape (n,).
        """
        raise NotImplementedError

    def reset(self) -> None:
        """Forget internal state (integrators, estimates, learned feed-forward)."""
        self.feedforward.fill(0.0)

    def status(self) -> dict[str, float]:
        """Law-specific values worth showing in /diagnostics (estimates, iterations); empty by default."""
        return {}

    def estimate_vector(self) -> Vec:
        """On-line parameter estimate of an adaptive law (published on controller/estimate); empty else."""
        return _EMPTY

    def gain(self, values: Sequence[float], field: str = "") -> Vec:
        """A per-joint gain vector from a gains tuple (see :func:`per_joint`)."""
        return per_joint(values, self.n, f"{self.name}: gains.{field}")


def per_joint(values: Sequence[float], n: int, what: str = "gain") -> Vec:
    """Expand a gains tuple to ``n`` joints: one value applies to all, else exactly ``n`` values.

    Raises:
        ValueError: wrong length (says which gain, how many values were given and how many needed).
    """
    arr = np.asarray(tuple(values), dtype=float).reshape(-1)
    if arr.shape[0] == 1:
        return np.full(n, float(arr[0]))
    if arr.shape[0] != n:
        raise ValueError(f"{what}: expected 1 or {n} values (one per joint), got {arr.shape[0]}")
    return arr


def clamp(u: Vec, limit: Vec, out: Vec | None = None) -> tuple[Vec, int]:
    """Clamp a command to symmetric per-joint limits.

    Args:
        u: command, shape (n,).
        limit: positive limits, shape (n,) (``inf`` = unlimited).
        out: optional output array (may be ``u`` itself).

    Returns:
        (clamped command, number of joints that were clamped).
    """
    n_clamped = int(np.count_nonzero(np.abs(u) > limit))
    res = np.clip(u, -limit, limit, out=out)
    return res, n_clamped


_EMPTY: Vec = np.zeros(0)

LAWS: dict[str, type[Law]] = {}

L = TypeVar("L", bound=type[Law])


def register(name: str) -> Callable[[L], L]:
    """Class decorator adding a law to :data:`LAWS` under ``name`` (and setting ``cls.name``).

    Raises:
        ValueError: the name is taken by another class.
    """

    def deco(cls: L) -> L:
        if name in LAWS and LAWS[name] is not cls:
            raise ValueError(f"control law '{name}' registered twice ({LAWS[name].__name__} and {cls.__name__})")
        cls.name = name
        LAWS[name] = cls
        return cls

    return deco


def make_law(name: str, model: RobotModel, gains: Any = None) -> Law:
    """Build the law ``name`` from the registry.

    Raises:
        ValueError: unknown law name (lists the known ones).
    """
    if name not in LAWS:
        raise ValueError(f"unknown control law '{name}' (known: {', '.join(sorted(LAWS))})")
    return LAWS[name](model, gains)
