"""``rc2 bag path``: the planar topics of a bag read back exactly and drawn into a PNG."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Point as Point
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Pose as Pose
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__PoseStamped as PoseStamped
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__PoseWithCovariance as PoseWithCovariance
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Quaternion as Quaternion
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Twist as Twist
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__TwistWithCovariance as TwistWithCovariance
from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__Vector3 as Vector3
from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Odometry as Odometry
from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Path as PathMsg
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__Header as Header

from rc2_bringup import bag_cli
from rc2_bringup.bagio import open_bag
from rc2_bringup.mobile_plot import planar_paths

from .test_bag_io import T0_NS, stamp, write_bag


def pose(x: float, y: float) -> Pose:
    return Pose(position=Point(x=x, y=y, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))


def odom(k: int, x: float, y: float) -> Odometry:
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    return Odometry(header=Header(stamp=stamp(k * 10_000_000), frame_id="odom"), child_frame_id="base_link",
                    pose=PoseWithCovariance(pose=pose(x, y), covariance=np.zeros(36)),
                    twist=TwistWithCovariance(twist=Twist(linear=zero, angular=zero), covariance=np.zeros(36)))


def test_planar_paths_and_png(tmp_path: Path) -> None:
    th = np.linspace(0, math.pi, 50)
    circle = np.column_stack([np.cos(th), np.sin(th)])
    plan = PathMsg(header=Header(stamp=stamp(0), frame_id="odom"), poses=[
        PoseStamped(header=Header(stamp=stamp(j), frame_id="odom"), pose=pose(float(x), float(y)))
        for j, (x, y) in enumerate(circle[::5])])
    topics = {
        "/ground_truth/odom": [(T0_NS + k, odom(k, float(x), float(y))) for k, (x, y) in enumerate(circle)],
        "/plan": [(T0_NS, plan)],
        "/goal_pose": [(T0_NS, PoseStamped(header=Header(stamp=stamp(0), frame_id="odom"), pose=pose(-1.0, 0.0)))],
    }
    write_bag(tmp_path / "bag", "mcap", topics)
    with open_bag(tmp_path / "bag") as bag:
        paths = planar_paths(bag)
    assert set(paths) == set(topics)
    np.testing.assert_array_equal(paths["/ground_truth/odom"][1], circle)  # CDR is lossless
    np.testing.assert_array_equal(paths["/plan"][1], circle[::5])
    np.testing.assert_array_equal(paths["/goal_pose"][1], [[-1.0, 0.0]])
    out = tmp_path / "p" / "path.png"
    assert bag_cli.main(["path", str(tmp_path / "bag"), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert bag_cli.main(["path", str(tmp_path / "bag"), "-o", str(out), "--topics", "/nope"]) == 1
