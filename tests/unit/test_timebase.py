"""The lockstep time base: stamps of steps, nearest-step matching, the last step of a run."""

from __future__ import annotations

import pytest

from rc2_core.timebase import final_step, final_time_s, nearest_step, step_ns


def test_stamps_are_exact_integer_nanoseconds() -> None:
    assert step_ns(0, 1000.0) == 0
    assert step_ns(1234, 1000.0) == 1_234_000_000
    assert step_ns(3, 300.0) == 10_000_000


def test_float_rebuilt_stamps_match_their_step() -> None:
    """Every stamp rebuilt from float seconds (k * 1e-3, truncated as clients do) names its own step."""
    for k in range(0, 10_001):
        t = k * 1e-3
        ns = int(t * 1e9)  # truncation: may be 1 ns below the exact stamp
        kk, err = nearest_step(ns, 1000.0)
        assert kk == k and abs(err) <= 2, (k, ns, err)


def test_a_stamp_between_steps_is_not_silently_rounded_far() -> None:
    k, err = nearest_step(1_000_400_000, 1000.0)  # 1.0004 s at 1 kHz
    assert k == 1000 and err == 400_000  # 0.4 of a step off: reported as such


@pytest.mark.parametrize(("duration", "rate", "k"), [(2.0, 1000.0, 2000), (1.0004, 1000.0, 1000), (1.0006, 1000, 1001),
                                                      (0.4, 3.0, 1), (0.55, 3.0, 2), (1e-6, 1000.0, 0)])
def test_final_step_is_the_nearest_reachable_step(duration: float, rate: float, k: int) -> None:
    assert final_step(duration, rate) == k
    assert final_time_s(duration, rate) == pytest.approx(k / rate, abs=1e-9)  # stamps are whole ns
