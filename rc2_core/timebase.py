"""The lockstep time base shared by the simulator, its participants and the launcher (pure).

State k of a run at ``rate_hz`` is stamped t_k = k / rate_hz, as integer nanoseconds
``round(k * 1e9 / rate_hz)``. Everything that must agree on a step (the simulator's last step,
the launcher's end of a run, a participant's matching of a stamp to a step) uses these functions.
"""

from __future__ import annotations

import math


def step_ns(k: int, rate_hz: float) -> int:
    """Stamp of state ``k`` [integer ns]."""
    return round(k * 1e9 / rate_hz)


def nearest_step(stamp_ns: int, rate_hz: float) -> tuple[int, int]:
    """(k, error_ns): the step whose stamp is nearest to ``stamp_ns`` and the signed distance to it.

    A stamp that a client rebuilt from float seconds may be a nanosecond or two off the exact one;
    it still names step k when ``abs(error_ns) < half a step``.
    """
    k = round(stamp_ns * rate_hz / 1e9)
    return k, stamp_ns - step_ns(k, rate_hz)


def final_step(duration_s: float, rate_hz: float) -> int:
    """The last step of a run of ``duration_s``: the first k with t_k >= duration - half a step.

    A duration that is not a whole number of steps (1.0004 s at 1 kHz) ends at the nearest step
    (k = 1000), never at a time the simulator cannot reach.
    """
    if not (math.isfinite(duration_s) and duration_s >= 0.0 and rate_hz > 0.0):
        raise ValueError(f"need a finite duration >= 0 and a rate > 0, got {duration_s}, {rate_hz}")
    return max(0, math.ceil(duration_s * rate_hz - 0.5 - 1e-9))


def final_time_s(duration_s: float, rate_hz: float) -> float:
    """Sim time of :func:`final_step` [s]."""
    return step_ns(final_step(duration_s, rate_hz), rate_hz) * 1e-9
