"""Message helpers shared by the mobile-robot nodes (planar poses <-> geometry_msgs, parameter coercion)."""

from __future__ import annotations

import math

from geometry_msgs.msg import Pose, Quaternion


def yaw_to_quaternion(theta: float) -> Quaternion:
    """Rotation about z by theta [rad] as a unit quaternion."""
    q = Quaternion()
    q.z, q.w = math.sin(theta / 2.0), math.cos(theta / 2.0)
    return q


def planar_pose(pose: Pose) -> tuple[float, float, float]:
    """(x, y, yaw) of a Pose (yaw of the z-y-x Euler angles; the base moves in the plane)."""
    o = pose.orientation
    yaw = math.atan2(2.0 * (o.w * o.z + o.x * o.y), 1.0 - 2.0 * (o.y * o.y + o.z * o.z))
    return float(pose.position.x), float(pose.position.y), yaw


def set_planar_pose(pose: Pose, x: float, y: float, theta: float) -> None:
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), 0.0
    pose.orientation = yaw_to_quaternion(float(theta))


def wheel_geometry(robot: str, r: float, d: float) -> tuple[float, float, str, str]:
    """(r, d, right joint, left joint) from the robot YAML, with nonzero r, d overriding it."""
    from rc2_core.robots import load_robot_spec

    ex = load_robot_spec(robot).extra
    if "wheel_radius" not in ex or "axle_length" not in ex:
        raise ValueError(f"robot '{robot}' has no wheel_radius / axle_length (not a differential drive)")
    return (r or float(ex["wheel_radius"]), d or float(ex["axle_length"]),
            str(ex.get("right_wheel_joint", "right_wheel_joint")), str(ex.get("left_wheel_joint", "left_wheel_joint")))
