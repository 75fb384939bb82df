"""Robot descriptions: where each robot's URDF lives and what its YAML adds to it.

Every robot of rc2 is one URDF (kinematics, inertias, joint and effort limits) loaded by both the
simulator (pybullet) and the model (Pinocchio), plus a small YAML beside it in ``config/robots``
for what a URDF cannot say (fixed or mobile base, default command mode, the end-effector frame,
default viscous friction).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml


class RobotConfigError(ValueError):
    """A robot description is missing or malformed (message names the file, key and reason)."""


def config_dir() -> Path:
    """The ``config/`` directory of the project (override with ``RC2_CONFIG_DIR``)."""
    env = os.environ.get("RC2_CONFIG_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent / "config"


def robots_dir() -> Path:
    return config_dir() / "robots"


def available_robots() -> list[str]:
    """Names of the robots in ``config/robots`` (one ``NAME.yaml`` each)."""
    return sorted(p.stem for p in robots_dir().glob("*.yaml"))


@dataclass(frozen=True)
class RobotSpec:
    """What rc2 knows about a robot besides its URDF.

    Attributes:
        name: robot name (the YAML file stem).
        urdf_path: absolute path of the URDF.
        base: ``"fixed"`` or ``"mobile"``.
        command_mode: default actuation, ``"torque"`` or ``"velocity"``.
        ee_frame: name of the end-effector (tip) frame in the URDF.
        plane: ``"xz"`` for the planar arms (vertical world x-z plane), ``""`` otherwise.
        viscous_friction: default viscous joint friction per joint [N m s/rad or N s/m].
        extra: any further robot-specific keys (e.g. wheel radius of a mobile base).
    """

    name: str
    urdf_path: Path
    base: str
    command_mode: str
    ee_frame: str
    plane: str
    viscous_friction: tuple[float, ...]
    extra: dict[str, Any]


_KNOWN_KEYS = {"urdf", "base", "command_mode", "ee_frame", "plane", "viscous_friction"}


def fixed_base_robots() -> list[str]:
    """Robots in config/robots whose YAML says ``base: fixed``."""
    return [r for r in available_robots() if load_robot_spec(r).base == "fixed"]


def resolve_urdf(robot: str) -> Path:
    """Return the URDF path of a robot given by name or by a path to a ``.urdf`` file."""
    if robot.endswith(".urdf"):
        path = Path(robot)
        if not path.is_file():
            raise RobotConfigError(f"{robot}: URDF file not found")
        return path.resolve()
    return load_robot_spec(robot).urdf_path


def load_robot_spec(name: str) -> RobotSpec:
    """Load and validate ``config/robots/NAME.yaml``.

    Raises:
        RobotConfigError: unknown robot, unreadable file, unknown key or bad value; the message
            names the file, the key and what to do.
    """
    path = robots_dir() / f"{name}.yaml"
    if not path.is_file():
        raise RobotConfigError(
            f"unknown robot '{name}': no {path} (available: {', '.join(available_robots())})"
        )
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise RobotConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise RobotConfigError(f"{path}: top level must be a mapping")

    def get(key: str, default: Any, kinds: tuple[type, ...]) -> Any:
        value = data.get(key, default)
        if not isinstance(value, kinds):
            raise RobotConfigError(f"{path}: key '{key}': expected {kinds[0].__name__}, got {value!r}")
        return value

    urdf_rel = get("urdf", f"{name}.urdf", (str,))
    urdf_path = (path.parent / urdf_rel).resolve()
    if not urdf_path.is_file():
        raise RobotConfigError(f"{path}: key 'urdf': file {urdf_path} not found")
    base = get("base", "fixed", (str,))
    if base not in ("fixed", "mobile"):
        raise RobotConfigError(f"{path}: key 'base': must be 'fixed' or 'mobile', got {base!r}")
    mode = get("command_mode", "torque", (str,))
    if mode not in ("torque", "velocity"):
        raise RobotConfigError(f"{path}: key 'command_mode': must be 'torque' or 'velocity', got {mode!r}")
    friction = get("viscous_friction", [], (list,))
    if not all(isinstance(f, (int, float)) and f >= 0 for f in friction):
        raise RobotConfigError(f"{path}: key 'viscous_friction': must be a list of numbers >= 0")
    extra = {k: v for k, v in data.items() if k not in _KNOWN_KEYS}
    return RobotSpec(
        name=name,
        urdf_path=urdf_path,
        base=base,
        command_mode=mode,
        ee_frame=get("ee_frame", "tip", (str,)),
        plane=get("plane", "", (str,)),
        viscous_friction=tuple(float(f) for f in friction),
        extra=extra,
    )


MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")


def urdf_joint_names(urdf_path: str | os.PathLike[str]) -> list[str]:
    """Names of the movable joints of a URDF in the order the model and the simulator use.

    Read from the XML alone (no pybullet, no Pinocchio), so that a launcher can check the lengths of
    per-joint parameters before anything starts. The order is the depth-first order of the kinematic
    tree from its root, children in file order: for the serial chains of rc2, the file order.

    Raises:
        RobotConfigError: the file cannot be read or parsed.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotConfigError(f"{urdf_path}: cannot read the URDF: {exc}") from exc
    joints = root.findall("joint")
    children: dict[str, list[Any]] = {}
    child_links = set()
    for j in joints:
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None:
            raise RobotConfigError(f"{urdf_path}: joint {j.get('name')!r} lacks a parent or child link")
        children.setdefault(parent.get("link", ""), []).append(j)
        child_links.add(child.get("link", ""))
    roots = [link.get("name", "") for link in root.findall("link") if link.get("name", "") not in child_links]
    names: list[str] = []

    def visit(link: str) -> None:
        for j in children.get(link, []):
            if j.get("type") in MOVABLE_JOINT_TYPES:
                names.append(str(j.get("name")))
            child = j.find("child")
            visit(child.get("link", "") if child is not None else "")

    for r in roots:
        visit(r)
    return names
