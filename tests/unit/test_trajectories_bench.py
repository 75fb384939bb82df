"""``rc2 bench trajectories`` compares the same trajectories: rc2's results agree with jtraj's and SciPy's.

Only agreement is asserted (never speed). The spline cases cover both tridiagonal boundary conditions and
a knot count where the old dense system was not used any more (the banded/tridiagonal construction must
give the same spline as SciPy's).
"""

from __future__ import annotations

import pytest

from rc2_bringup.benchmarks import trajectories


@pytest.mark.parametrize("boundary", ["natural", "clamped"])
@pytest.mark.parametrize(("k", "samples"), [(3, 200), (12, 3001), (60, 5001)])  # 3001: blocks; 5001: PPoly
def test_spline_agrees_with_scipy(boundary: str, k: int, samples: int) -> None:
    r = trajectories.bench_spline(n=3, k=k, samples=samples, reps=1, boundary=boundary)
    assert r["max_difference"] <= trajectories.AGREE_TOL


def test_quintic_agrees_with_jtraj() -> None:
    pytest.importorskip("roboticstoolbox")
    r = trajectories.bench_quintic(n=7, samples=300, reps=1)
    assert r is not None and r["max_difference"] <= trajectories.AGREE_TOL
