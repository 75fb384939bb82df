"""Joint friction model: viscous plus optional (smoothed) Coulomb friction, pure numpy.

The torque friction applies to joint i moving at qd_i is

    tau_f,i = -Fv_i qd_i - Fc_i tanh(qd_i / v_s)              (002 eqs. (47), (48), sign -> tanh)

with viscous coefficients Fv [N m s/rad or N s/m], Coulomb levels Fc [N m or N] and a smoothing
velocity v_s [rad/s or m/s] (tanh replaces sign(qd) so that the model is smooth and an explicit
integrator does not chatter at qd = 0; as v_s -> 0 it tends to -Fc sign(qd)). The simulator adds
``torque(qd)`` to the actuator torque; a momentum residual that knows the model adds the same term.
So the robot obeys M qdd + C qd + g = tau + tau_f, and with Coulomb friction off
``tau_f = -F_v qd`` as in 001 (free swing with viscous friction 0.1 N m s/rad); 002 eq. (49) writes the
same terms F_v qd + F_c sign(qd) on the left-hand side.

References:
    001_2ecc37e68e51603c.txt (viscous joint friction of the free-swing case);
    002_115a9099085e86c9.txt eqs. (47) (viscous), (48) (Coulomb), (49) (complete model), (177) (friction in the
    momentum dynamics).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Default Coulomb smoothing velocity [rad/s or m/s]: tanh(qd / 1e-2) reaches 99.5 % of the Coulomb
#: level at |qd| = 0.03 rad/s, small against the motions of the course's examples (~1 rad/s).
DEFAULT_COULOMB_SMOOTHING = 1e-2


class Friction:
    """Viscous + smoothed Coulomb joint friction.

    Args:
        viscous: (n,) viscous coefficients Fv >= 0 [N m s/rad or N s/m].
        coulomb: (n,) Coulomb friction levels Fc >= 0 [N m or N]; empty or ``None`` = none.
        smoothing: v_s > 0, the tanh smoothing velocity [rad/s or m/s].

    Raises:
        ValueError: negative or non-finite coefficients, sizes that differ, smoothing <= 0.
    """

    def __init__(self, viscous: Sequence[float] | FloatArray, coulomb: Sequence[float] | FloatArray | None = None,
                 smoothing: float = DEFAULT_COULOMB_SMOOTHING) -> None:
        fv = np.asarray(viscous, dtype=float).reshape(-1)
        fc = np.zeros_like(fv) if coulomb is None or len(coulomb) == 0 else np.asarray(coulomb, dtype=float).reshape(-1)
        if fc.shape != fv.shape:
            raise ValueError(f"coulomb friction has {fc.size} entries but viscous friction has {fv.size}")
        for name, arr in (("viscous", fv), ("coulomb", fc)):
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise ValueError(f"{name} friction must be finite and >= 0, got {arr.tolist()}")
        if not np.isfinite(smoothing) or smoothing <= 0:
            raise ValueError(f"Coulomb smoothing velocity must be > 0, got {smoothing}")
        self.viscous: FloatArray = fv
        self.coulomb: FloatArray = fc
        self.smoothing = float(smoothing)

    @classmethod
    def zero(cls, n: int) -> Friction:
        """No friction on n joints."""
        return cls(np.zeros(n))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.viscous.size)

    @property
    def is_zero(self) -> bool:
        """True when every coefficient is zero (the model applies no torque)."""
        return not (np.any(self.viscous) or np.any(self.coulomb))

    def torque(self, qd: npt.ArrayLike) -> FloatArray:
        """The torque friction applies to the joints, tau_f = -Fv qd - Fc tanh(qd / v_s).

        Args:
            qd: (n,) joint velocities [rad/s or m/s].

        Returns:
            (n,) tau_f [N m or N] (opposes the motion: qd . tau_f <= 0).

        Raises:
            ValueError: qd of the wrong size.
        """
        v = np.asarray(qd, dtype=float)
        if v.shape != self.viscous.shape:
            raise ValueError(f"qd: expected shape {self.viscous.shape}, got {v.shape}")
        tau: FloatArray = -self.viscous * v - self.coulomb * np.tanh(v / self.smoothing)
        return tau

    def dissipated_power(self, qd: npt.ArrayLike) -> float:
        """Power friction removes from the robot, -qd . tau_f >= 0 [W]."""
        v = np.asarray(qd, dtype=float)
        return float(-v @ self.torque(v))

    def __repr__(self) -> str:
        return f"Friction(viscous={self.viscous.tolist()}, coulomb={self.coulomb.tolist()}, smoothing={self.smoothing})"
