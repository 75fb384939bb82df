"""Actuator dynamics between the commanded and the applied joint torque (pure numpy, no ROS, no pybullet).

``ideal``: the commanded torque acts at once (what :class:`rc2_sim.physics.Simulation` does without an
actuator). :class:`DcMotor`: a DC servomotor behind a closed current loop (003 ch. 5, Problems 5.2-5.3,
the block scheme of Fig. S5.3): the drive turns the commanded joint torque into a current reference
i_ref = τ_c / k_t, saturated at the current limit, and the inner current loop makes the armature current
follow it as a first-order lag (the loop's time constant T_i; the armature's L_a/R_a and the PI of
Problem 5.3 reduce to it once the loop is closed and the back EMF is compensated),

    T_i di/dt + i = sat(i_ref),       τ = k_t i     (joint side: k_t includes the gear ratio).

With the reference held over a step of dt (the simulator's zero-order hold) the loop is integrated exactly:

    i_{k+1} = i_r + (i_k − i_r) e^{−dt/T_i},
    τ̄_k = k_t (i_r + (i_k − i_r) (T_i/dt) (1 − e^{−dt/T_i}))      (the torque averaged over the step),

and τ̄_k is what the simulator applies during step k: the torque impulse of the step equals that of the
continuous current. A step command therefore reaches 63 % of its value after T_i and 95 % after 3 T_i.

References:
    003 ch. 5 (electric servomotor with current feedback, Problems 5.2-5.3); 002 §5.8.2 (motors).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]

ACTUATOR_MODELS = ("ideal", "dc_motor")


def _per_joint(values: Sequence[float], n: int, what: str, positive: bool = True) -> Vec:
    if len(values) not in (1, n):
        raise ValueError(f"actuator.{what}: expected 1 or {n} values, got {len(values)}")
    arr = np.full(n, float(values[0])) if len(values) == 1 else np.array([float(v) for v in values])
    if np.any(np.isnan(arr)) or (positive and np.any(arr <= 0)):
        raise ValueError(f"actuator.{what} must be > 0, got {list(values)}")
    return arr


@dataclass
class DcMotor:
    """Per-joint DC motors with a closed current loop (see module docstring).

    Args:
        n: number of joints.
        time_constant_s: current-loop time constant T_i per joint (1 or n values) [s].
        torque_constant: joint-side torque constant k_t per joint [N m/A] (gear ratio included).
        current_limit: |i| <= i_max per joint [A] (inf = none).

    Raises:
        ValueError: a non-positive or wrongly sized parameter.
    """

    n: int
    time_constant_s: Sequence[float] = (0.005,)
    torque_constant: Sequence[float] = (1.0,)
    current_limit: Sequence[float] = (math.inf,)

    def __post_init__(self) -> None:
        self.T: Vec = _per_joint(self.time_constant_s, self.n, "time_constant_s")
        self.kt: Vec = _per_joint(self.torque_constant, self.n, "torque_constant")
        self.i_max: Vec = _per_joint(self.current_limit, self.n, "current_limit")
        if np.any(~np.isfinite(self.T)) or np.any(~np.isfinite(self.kt)):
            raise ValueError("actuator.time_constant_s and actuator.torque_constant must be finite")
        self.current: Vec = np.zeros(self.n)
        self._dt = -1.0

    @property
    def torque_limit(self) -> Vec:
        """Largest joint torque the current limit allows, k_t i_max [N m]."""
        return np.asarray(self.kt * self.i_max, dtype=float)

    def reset(self) -> None:
        """Zero current (the robot restarted at rest)."""
        self.current.fill(0.0)

    def _coefficients(self, dt: float) -> None:
        if dt != self._dt:
            self._dt = dt
            self._decay = np.exp(-dt / self.T)
            self._mean = self.T / dt * (1.0 - self._decay)  # ∫_0^dt e^{-s/T} ds / dt

    def step(self, tau_cmd: Vec, dt: float) -> tuple[Vec, NDArray[np.bool_]]:
        """Advance the current loops over one step with the command held.

        Returns:
            (the joint torque averaged over the step [N m], per joint True where the current reference
            was saturated).
        """
        self._coefficients(dt)
        i_ref = tau_cmd / self.kt
        i_r = np.clip(i_ref, -self.i_max, self.i_max)
        gap = self.current - i_r
        tau = self.kt * (i_r + gap * self._mean)
        self.current = i_r + gap * self._decay
        return np.asarray(tau, dtype=float), np.asarray(i_r != i_ref)


@dataclass
class ElasticTransmission:
    """Elastic joints: a torsional spring of stiffness K between each motor (θ, joint side) and its link (q).

    The motor obeys B_m θ̈ + F_m θ̇ + K (θ − q) = τ (002 §5.8.3, eq. (49) with the spring added); the link
    receives the spring torque K (θ − q). One step (semi-implicit Euler, as the links): the spring torque
    of the state at the start of the step acts on both sides, then θ̇ and θ advance. This is the
    integrator of ``rc2_control.elastic.ElasticJointRobot.step``.

    Args:
        n: number of joints.
        stiffness: K per joint [N m/rad] (> 0).
        motor_inertia: B_m per joint, joint side [kg m²] (> 0).
        motor_damping: F_m per joint [N m s/rad] (>= 0).

    Raises:
        ValueError: a wrongly sized or non-positive parameter.
    """

    n: int
    stiffness: Sequence[float] = (1000.0,)
    motor_inertia: Sequence[float] = (0.1,)
    motor_damping: Sequence[float] = (0.0,)

    def __post_init__(self) -> None:
        self.K: Vec = _per_joint(self.stiffness, self.n, "stiffness")
        self.B: Vec = _per_joint(self.motor_inertia, self.n, "motor_inertia")
        self.Fm: Vec = _per_joint(self.motor_damping, self.n, "motor_damping", positive=False)
        if np.any(self.Fm < 0) or not np.isfinite(np.concatenate([self.K, self.B, self.Fm])).all():
            raise ValueError("elastic: motor_damping must be >= 0 and every value finite")
        self.theta: Vec = np.zeros(self.n)
        self.theta_dot: Vec = np.zeros(self.n)

    def reset(self, q: Vec, qd: Vec, gravity: Vec) -> None:
        """Motor at the position that holds the link at rest against gravity, K (θ − q) = g(q), moving with it."""
        self.theta = np.asarray(q + gravity / self.K, dtype=float)
        self.theta_dot = np.asarray(qd, dtype=float).copy()

    def step(self, tau: Vec, q: Vec, dt: float) -> Vec:
        """Advance the motors over one step under the motor torque ``tau``; the spring torque on the links."""
        spring = self.K * (self.theta - q)
        self.theta_dot = self.theta_dot + dt * (tau - spring - self.Fm * self.theta_dot) / self.B
        self.theta = self.theta + dt * self.theta_dot
        return np.asarray(spring, dtype=float)


def elastic_from_description(block: object, n: int) -> ElasticTransmission:
    """The elastic transmission of a robot description's ``elastic:`` block (config/robots/*.yaml):
    ``stiffness``, ``rotor_inertia`` and ``gear_ratio`` (B_m = n_r² I_m, 002 eq. (49)), ``motor_damping``.

    Raises:
        ValueError: a missing key or a bad value (says which).
    """
    if not isinstance(block, dict):
        raise ValueError(f"robot description: 'elastic' must be a mapping, got {block!r}")
    try:
        i_m = _per_joint(block["rotor_inertia"], n, "rotor_inertia")
        n_r = _per_joint(block["gear_ratio"], n, "gear_ratio")
        return ElasticTransmission(n, tuple(block["stiffness"]), tuple(n_r**2 * i_m),
                                   tuple(block.get("motor_damping", (0.0,))))
    except (KeyError, TypeError) as exc:
        raise ValueError(f"robot description: 'elastic' needs stiffness, rotor_inertia and gear_ratio lists "
                         f"({exc!r})") from exc
