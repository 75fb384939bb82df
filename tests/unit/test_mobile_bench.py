"""``rc2 bench mobile`` runs, and its ground truth is honest (the exact method on held commands is exact)."""

from __future__ import annotations

import pytest

from rc2_bringup.benchmarks import mobile as bench

ROUNDING = 1e-12  # [m/m] exact odometry on zero-order-held commands: rounding only (003 Problem 11.17)


def test_exact_method_is_exact_on_held_commands_and_not_on_varying_ones() -> None:
    _drift, worst, dist = bench.drift_run("exact", 0.05, 5.0, continuous=False)
    assert dist == pytest.approx(2.5, rel=1e-9)  # 0.5 m/s for 5 s, all forward
    assert worst < ROUNDING
    # commands varying inside Ts: Runge-Kutta and exact both err, by O(Ts^2), far above rounding
    assert bench.drift_run("exact", 0.05, 5.0, continuous=True)[1] > 1e3 * ROUNDING


def test_bench_quick_run_prints_every_method(capsys) -> None:
    assert bench.main(["--quick"]) == 0
    out = capsys.readouterr().out
    for word in ("euler drift", "runge_kutta drift", "exact drift", "zoh", "continuous", "posture regulation"):
        assert word in out
