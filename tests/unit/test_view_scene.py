"""The live view's scene (rc2_bringup.view.RobotScene, issue 17): one segment per URDF joint, from
the parent link's origin to the child link's, every pose by RobotModel.fk; no rclpy, no rerun."""

from __future__ import annotations

import numpy as np

from rc2_bringup.view import RobotScene
from rc2_control.model import RobotModel

FK_TOL = 1e-12  # the scene copies fk's translations: equality up to float64 copies


def test_segments_follow_fk() -> None:
    scene = RobotScene("planar_2r")
    model = RobotModel.from_robot("planar_2r")
    assert scene.edges == [("base_link", "link1"), ("link1", "link2"), ("link2", "tip")]
    q = np.array([0.7, -1.1])
    seg = scene.segments(scene.poses(q))
    assert seg.shape == (3, 2, 3)
    for (p, c), (a, b) in zip(scene.edges, seg):
        assert np.max(np.abs(a - model.fk(q, p)[:3, 3])) < FK_TOL
        assert np.max(np.abs(b - model.fk(q, c)[:3, 3])) < FK_TOL


def test_joint_order_from_names() -> None:
    scene = RobotScene("planar_2r")
    assert scene.order(["joint2", "joint1"]) == [1, 0]
    assert scene.order(["joint1"]) is None  # a state that lacks a joint is not drawn
