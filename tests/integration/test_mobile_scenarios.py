"""Mobile bases through ``rc2 launch``: the sim node hosts the base, odometry and mobile_controller close the loop.

003 §11.6.2 posture regulation (scenario ``diffdrive_posture_regulation``), checked on the bag.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.integration

GOAL_POS_TOL = 0.01  # [m] issue 12: the origin within 1 cm ...
GOAL_ANGLE_TOL = math.radians(1.0)  # ... and 1 degree
# Runge-Kutta odometry against the exact per-step arc at Ts = 0.01 s: ~1e-4 m per m (rc2 bench mobile)
ODOM_TOL = 2e-3


def _poses(bag, topic: str) -> tuple[np.ndarray, np.ndarray]:
    msgs = [m for _t, m in bag.messages(topic)]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    q = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                   2.0 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)] for m in msgs])
    return t, q


def test_diffdrive_posture_regulation_reaches_the_origin(run_scenario, tmp_path: Path) -> None:
    res = run_scenario("diffdrive_posture_regulation")
    assert res.returncode == 0, res.stdout
    t, truth = _poses(res.bag, "/ground_truth/odom")
    assert len(t) == 1201 and t[-1] == pytest.approx(12.0)
    assert np.hypot(*truth[-1, :2]) < GOAL_POS_TOL
    assert abs(math.remainder(truth[-1, 2], 2 * math.pi)) < GOAL_ANGLE_TOL
    _t, odom = _poses(res.bag, "/odom")
    assert np.max(np.hypot(*(odom[:, :2] - truth[: len(odom), :2]).T)) < ODOM_TOL
    # the plot a user asks for: the path in the plane
    from rc2_bringup import bag_cli

    png = tmp_path / "path.png"
    assert bag_cli.main(["path", str(res.bag_dir), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000
