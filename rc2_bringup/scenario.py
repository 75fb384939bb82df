"""Scenario files: schema, validation, command-line overrides and the node launch plan.

A scenario (``config/scenarios/NAME.yaml``, documented in ``docs/scenarios.md``) names the robot,
the nodes to run (module, name, namespace, parameters, remaps, ``required``, respawn policy), what
to record and for how long in sim seconds. :func:`load_scenario` reads and validates one and
:func:`apply_overrides` applies ``--set node.param=value`` / ``--duration`` before anything runs:
every error is a :class:`ScenarioError` whose message names the file, the key and the reason.

``rc2 scenarios`` lists the scenarios with their descriptions (``--check`` validates them all).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import importlib
import importlib.util
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from rc2_core.params import validate_fields
from rc2_core.robots import RobotConfigError, config_dir, load_robot_spec

# short module names usable in scenarios -> python module implementing the node
NODE_MODULES: dict[str, str] = {
    "sim": "rc2_sim.nodes.sim_node",
    "controller": "rc2_control.nodes.controller_node",
    "trajectory_planner": "rc2_planning.nodes.planner_node",
    "collision_detector": "rc2_control.nodes.collision_detector_node",
    "odometry": "rc2_control.nodes.odometry_node",
    "mobile_controller": "rc2_control.nodes.mobile_controller_node",
    "mobile_planner": "rc2_planning.nodes.mobile_planner_node",
    "feature_extractor": "rc2_vision.nodes.feature_extractor_node",
    "visual_servo": "rc2_vision.nodes.visual_servo_node",
    "motion_planner": "rc2_planning.nodes.motion_planner_node",
    "recorder": "rc2_bringup.recorder",
    "viewer": "rc2_bringup.view",
}
# modules whose node subscribes /joint_states by default (for the sim's expected_subscribers)
JOINT_STATES_SUBSCRIBERS = {"controller", "collision_detector", "viewer"}

TOP_KEYS = {"description", "robot", "duration", "record", "storage", "domain_id", "nodes", "view",
            "sigint_timeout_s", "sigterm_timeout_s", "wall_timeout_s"}
NODE_KEYS = {"module", "name", "namespace", "parameters", "remaps", "required", "respawn",
             "respawn_delay", "respawn_max_retries", "joint_states_subscriber"}
STORAGES = ("mcap", "sqlite3")


class ScenarioError(ValueError):
    """A scenario is invalid; the message names the file, the key and the reason."""


@dataclass
class NodeSpec:
    """One node of a scenario (one OS process).

    Attributes:
        module: short name (``sim``, ``controller``...) or dotted python module with ``main(argv)``.
        name: node name (unique in the scenario with its namespace).
        namespace: ROS namespace, ``""`` for the root.
        parameters: ``ros__parameters`` of the node (dotted names for nested parameters).
        remaps: topic remappings ``from -> to``.
        required: the run ends (non-zero) when this node exits.
        respawn: restart the node when it exits while the run is not shutting down.
        respawn_delay: wall seconds before a respawn.
        respawn_max_retries: respawns allowed (-1 = unlimited).
        joint_states_subscriber: counts towards the sim's ``expected_subscribers``.
    """

    module: str
    name: str
    namespace: str = ""
    parameters: dict[str, Any] = field(default_factory=dict)
    remaps: dict[str, str] = field(default_factory=dict)
    required: bool = False
    respawn: bool = False
    respawn_delay: float = 1.0
    respawn_max_retries: int = 3
    joint_states_subscriber: bool = False

    @property
    def python_module(self) -> str:
        return NODE_MODULES.get(self.module, self.module)

    @property
    def fq_name(self) -> str:
        ns = "/" + self.namespace.strip("/") if self.namespace.strip("/") else ""
        return f"{ns}/{self.name}"


@dataclass
class Scenario:
    """A validated scenario.

    Attributes:
        path: file it came from (``<string>`` when built from a mapping).
        robot: robot name (``config/robots/NAME.yaml``).
        duration: run length [sim s]; the run ends when ``/clock`` reaches it.
        record: topics to record; empty tuple = all topics; ``None`` = record nothing.
        storage: ``mcap`` or ``sqlite3``.
        nodes: the nodes, in start order.
        domain_id: fixed ROS_DOMAIN_ID, or ``None`` to allocate a free one.
        sigint_timeout_s / sigterm_timeout_s: wall seconds before escalating to SIGTERM / SIGKILL.
        wall_timeout_s: abort the run after this much wall time (0 = derived from the duration).
    """

    path: str
    robot: str
    duration: float
    nodes: list[NodeSpec]
    record: tuple[str, ...] | None = ()
    storage: str = "mcap"
    description: str = ""
    domain_id: int | None = None
    sigint_timeout_s: float = 5.0
    sigterm_timeout_s: float = 3.0
    wall_timeout_s: float = 0.0

    @property
    def name(self) -> str:
        return Path(self.path).stem

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)

    def records_topic(self, topic: str) -> bool:
        """Whether the run's bag records ``topic`` (an absolute name). A relative name in ``record`` is
        the recorder's, which runs in the root namespace: ``ft_sensor/wrench`` is ``/ft_sensor/wrench``."""
        if self.record is None:
            return False
        return not self.record or "/" + topic.lstrip("/") in {"/" + t.lstrip("/") for t in self.record}

    def effective_wall_timeout_s(self) -> float:
        """Wall-clock limit of the run [s]: explicit, or generous for a 250 steps/s worst case."""
        if self.wall_timeout_s > 0:
            return self.wall_timeout_s
        return 60.0 + 8.0 * self.duration


# --- locating and listing -----------------------------------------------------------------------


def scenarios_dir() -> Path:
    return config_dir() / "scenarios"


def available_scenarios() -> list[str]:
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def resolve_scenario_path(name_or_path: str) -> Path:
    """A ``.yaml`` path, or a scenario name in ``config/scenarios``."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ScenarioError(f"{name_or_path}: scenario file not found")
        return p.resolve()
    candidate = scenarios_dir() / f"{name_or_path}.yaml"
    if not candidate.is_file():
        raise ScenarioError(
            f"unknown scenario '{name_or_path}': no {candidate} (available: {', '.join(available_scenarios())})"
        )
    return candidate


# --- validation ---------------------------------------------------------------------------------


def _type_name(value: Any) -> str:
    return type(value).__name__


class _Checker:
    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: key '{key}': {reason}")

    def number(self, value: Any, key: str, low: float | None = None, strict_low: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r} ({_type_name(value)})")
        if low is not None and (value < low or (strict_low and value == low)):
            raise self.fail(key, f"must be {'>' if strict_low else '>='} {low}, got {value}")
        return float(value)

    def integer(self, value: Any, key: str, low: int | None = None, high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"expected an integer, got {value!r} ({_type_name(value)})")
        if (low is not None and value < low) or (high is not None and value > high):
            raise self.fail(key, f"must be in [{low}, {high}], got {value}")
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {value!r} ({_type_name(value)})")
        return value

    def string(self, value: Any, key: str, nonempty: bool = True) -> str:
        if not isinstance(value, str) or (nonempty and not value):
            raise self.fail(key, f"expected a non-empty string, got {value!r}")
        return value

    def mapping(self, value: Any, key: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise self.fail(key, f"expected a mapping with string keys, got {value!r}")
        return dict(value)

    def unknown(self, data: Mapping[str, Any], known: set[str], where: str) -> None:
        for k in data:
            if k not in known:
                raise self.fail(f"{where}{k}", f"unknown key (allowed: {', '.join(sorted(known))})")


def _check_param_value(chk: _Checker, value: Any, key: str) -> Any:
    """ROS parameter values: bool, int, float, str, or a non-nested list of one kind."""
    if isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise chk.fail(key, f"not a finite number: {value!r}")
        return value
    if isinstance(value, (list, tuple)):
        items = list(value)
        if any(isinstance(v, (list, tuple, dict)) or v is None for v in items):
            raise chk.fail(key, f"lists must be flat lists of numbers, strings or booleans, got {value!r}")
        kinds = {bool if isinstance(v, bool) else (float if isinstance(v, (int, float)) else str) for v in items}
        if len(kinds) > 1:
            raise chk.fail(key, f"list mixes types {sorted(k.__name__ for k in kinds)}: {value!r}")
        if kinds == {float}:
            if any(isinstance(v, float) for v in items):  # a float list: write every element as float
                items = [float(v) for v in items]
            if not all(math.isfinite(v) for v in items):
                raise chk.fail(key, f"list holds a non-finite number: {value!r}")
        return items
    raise chk.fail(key, f"unsupported parameter value {value!r} ({_type_name(value)}); "
                        "use a number, string, boolean or flat list")


def _flatten(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings become dotted names: ``{gains: {kp: 1}}`` -> ``{"gains.kp": 1}``."""
    out: dict[str, Any] = {}
    for k, v in params.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, name + "."))
        else:
            out[name] = v
    return out


def module_exists(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def parse_scenario(data: Any, path: str = "<string>", check_modules: bool = True) -> Scenario:
    """Validate a scenario mapping (as loaded from YAML).

    Raises:
        ScenarioError: unknown key, missing or unknown robot, bad type or value, unknown node
            module, duplicate node name; the message names the file, the key and the reason.
    """
    chk = _Checker(path)
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping, got {_type_name(data)}")
    chk.unknown(data, TOP_KEYS, "")
    if "robot" not in data:
        raise chk.fail("robot", "missing (every scenario names its robot)")
    robot = chk.string(data["robot"], "robot")
    try:
        load_robot_spec(robot)
    except RobotConfigError as exc:
        raise chk.fail("robot", str(exc)) from exc
    if "duration" not in data:
        raise chk.fail("duration", "missing (run length in sim seconds)")
    duration = chk.number(data["duration"], "duration", low=0.0, strict_low=True)

    record_raw = data.get("record", "all")
    record: tuple[str, ...] | None
    if record_raw in ("all", True):
        record = ()
    elif record_raw in ("none", False, None):
        record = None
    elif isinstance(record_raw, list) and record_raw and all(isinstance(t, str) and t for t in record_raw):
        record = tuple(record_raw)
    else:
        raise chk.fail("record", f"expected 'all', 'none' or a non-empty list of topic names, got {record_raw!r}")
    storage = data.get("storage", "mcap")
    if storage not in STORAGES:
        raise chk.fail("storage", f"must be one of {list(STORAGES)}, got {storage!r}")
    domain_id = data.get("domain_id")
    if domain_id is not None:
        domain_id = chk.integer(domain_id, "domain_id", 0, 232)

    nodes_raw = data.get("nodes")
    if not isinstance(nodes_raw, list) or not nodes_raw:
        raise chk.fail("nodes", f"expected a non-empty list of nodes, got {nodes_raw!r}")
    nodes: list[NodeSpec] = []
    seen: set[str] = set()
    for i, raw in enumerate(nodes_raw):
        where = f"nodes[{i}]"
        if not isinstance(raw, dict):
            raise chk.fail(where, f"expected a mapping, got {raw!r}")
        chk.unknown(raw, NODE_KEYS, where + ".")
        if "module" not in raw:
            raise chk.fail(f"{where}.module", "missing")
        module = chk.string(raw["module"], f"{where}.module")
        if module == "recorder":
            raise chk.fail(f"{where}.module", "the recorder is added by the launcher; use 'record:' and 'storage:'")
        pymod = NODE_MODULES.get(module, module)
        if check_modules and (module not in NODE_MODULES and "." not in module):
            raise chk.fail(f"{where}.module", f"unknown node module '{module}' (short names: "
                                              f"{', '.join(k for k in NODE_MODULES if k != 'recorder')}, "
                                              "or a dotted python module)")
        if check_modules and not module_exists(pymod):
            raise chk.fail(f"{where}.module", f"unknown node module '{module}': python module {pymod} not found")
        name = chk.string(raw.get("name", module.rsplit(".", 1)[-1]), f"{where}.name")
        if not name.replace("_", "a").isalnum() or name[0].isdigit():
            raise chk.fail(f"{where}.name", f"not a valid ROS node name: {name!r}")
        namespace = chk.string(raw.get("namespace", ""), f"{where}.namespace", nonempty=False)
        params = _flatten(chk.mapping(raw.get("parameters"), f"{where}.parameters"))
        params = {k: _check_param_value(chk, v, f"{where}.parameters.{k}") for k, v in params.items()}
        remaps = chk.mapping(raw.get("remaps"), f"{where}.remaps")
        for k, v in remaps.items():
            chk.string(v, f"{where}.remaps.{k}")
        spec = NodeSpec(
            module=module, name=name, namespace=namespace, parameters=params, remaps=dict(remaps),
            required=chk.boolean(raw.get("required", False), f"{where}.required"),
            respawn=chk.boolean(raw.get("respawn", False), f"{where}.respawn"),
            respawn_delay=chk.number(raw.get("respawn_delay", 1.0), f"{where}.respawn_delay", low=0.0),
            respawn_max_retries=chk.integer(raw.get("respawn_max_retries", 3), f"{where}.respawn_max_retries", -1),
            joint_states_subscriber=chk.boolean(
                raw.get("joint_states_subscriber", module in JOINT_STATES_SUBSCRIBERS),
                f"{where}.joint_states_subscriber"),
        )
        if spec.fq_name in seen:
            raise chk.fail(f"{where}.name", f"duplicate node name {spec.fq_name}")
        seen.add(spec.fq_name)
        nodes.append(spec)
    if chk.boolean(data.get("view", False), "view") and not any(n.fq_name == "/viewer" for n in nodes):
        # the live view (rc2_bringup.view): a state subscriber the simulator waits for, so it sees state 0
        nodes.append(NodeSpec(module="viewer", name="viewer", joint_states_subscriber=True))

    return Scenario(
        path=path, robot=robot, duration=duration, nodes=nodes, record=record, storage=storage,
        description=str(data.get("description", "")), domain_id=domain_id,
        sigint_timeout_s=chk.number(data.get("sigint_timeout_s", 5.0), "sigint_timeout_s", low=0.0),
        sigterm_timeout_s=chk.number(data.get("sigterm_timeout_s", 3.0), "sigterm_timeout_s", low=0.0),
        wall_timeout_s=chk.number(data.get("wall_timeout_s", 0.0), "wall_timeout_s", low=0.0),
    )


def load_scenario(name_or_path: str, check_modules: bool = True) -> Scenario:
    """Read and validate a scenario file given by path or by name (``config/scenarios``)."""
    path = resolve_scenario_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}") from exc
    return parse_scenario(data, str(path), check_modules=check_modules)


def parse_set(item: str) -> tuple[str, str, Any]:
    """``node.param=value`` -> (node, param, value); the value is parsed as YAML (``[1, 2]``, ``true``)."""
    if "=" not in item:
        raise ScenarioError(f"--set {item!r}: expected NODE.PARAM=VALUE")
    lhs, rhs = item.split("=", 1)
    if "." not in lhs or lhs.startswith(".") or lhs.endswith("."):
        raise ScenarioError(f"--set {item!r}: expected NODE.PARAM=VALUE (e.g. controller.law=pd)")
    node, param = lhs.split(".", 1)
    try:
        value = yaml.safe_load(rhs) if rhs.strip() else ""
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {item!r}: value is not valid YAML: {exc}") from exc
    return node, param, value


def apply_overrides(scenario: Scenario, sets: Sequence[str] = (), duration: float | None = None) -> Scenario:
    """A copy of ``scenario`` with ``--set`` items and a ``--duration`` applied (validated)."""
    out = copy.deepcopy(scenario)
    chk = _Checker(scenario.path)
    if duration is not None:
        out.duration = chk.number(duration, "--duration", low=0.0, strict_low=True)
    names = [n.name for n in out.nodes]
    for item in sets:
        node, param, value = parse_set(item)
        if node not in names:
            raise ScenarioError(
                f"--set {item!r}: no node named '{node}' in {scenario.path} (nodes: {', '.join(names)})")
        spec = out.node(node)
        value = value if not isinstance(value, dict) else None
        if value is None:
            raise ScenarioError(f"--set {item!r}: value must be a number, string, boolean or flat list")
        spec.parameters[param] = _check_param_value(chk, value, f"--set {node}.{param}")
    return out


# --- node parameter files -----------------------------------------------------------------------


ALWAYS_ALLOWED = {"use_sim_time"}


def _typed_default(f: dataclasses.Field[Any]) -> Any:
    """The field's default; an empty tuple becomes a one-element sample of its annotated item type."""
    if f.default == () and isinstance(f.type, str):
        for name, sample in (("bool", False), ("int", 0), ("float", 0.0), ("str", "")):
            if f"[{name}" in f.type.replace(" ", ""):
                return (sample,)
    return f.default


def _fields(prefix: str, cls: type[Any]) -> dict[str, Any]:
    return {prefix + f.name: _typed_default(f) for f in dataclasses.fields(cls)
            if "description" in f.metadata and f.default is not dataclasses.MISSING}


def _param_defaults(python_module: str, params: Mapping[str, Any]) -> tuple[dict[str, Any], bool]:
    """Defaults of a node module's declared parameters, and whether that list is complete."""
    defaults: dict[str, Any] = {}
    groups, complete = param_groups(python_module, params)
    for prefix, cls in groups:
        defaults.update(_fields(prefix, cls))
    return defaults, complete


def param_groups(python_module: str, params: Mapping[str, Any]) -> tuple[list[tuple[str, type[Any]]], bool]:
    """(prefix, parameter dataclass) pairs a node module declares, and whether that list is complete.

    A node module states its parameters through ``PARAMETER_GROUPS`` (prefix -> dataclass, a
    ``<name>`` part in a prefix matching any word) or ``all_param_classes(law)``; otherwise the
    ``param`` fields of the dataclasses defined in it are used (then the list may be incomplete).
    """
    try:
        mod = importlib.import_module(python_module)
    except Exception:  # a broken node module fails in its own process, with its own message
        return [], False
    out: list[tuple[str, type[Any]]] = []
    groups = getattr(mod, "PARAMETER_GROUPS", None)
    classes = getattr(mod, "all_param_classes", None)
    pairs: list[tuple[str, type[Any]]] | None = None
    if callable(classes):  # law-dependent groups (the controller): preferred over PARAMETER_GROUPS
        law = params.get("law")
        try:
            if law is None:  # law not set: the default law of the top-level parameter class
                for obj in vars(mod).values():
                    if isinstance(obj, type) and dataclasses.is_dataclass(obj) and "law" in _fields("", obj):
                        law = _fields("", obj)["law"]
                        break
            pairs = list(classes(law)) if law is not None else None
        except KeyError:
            raise ScenarioError(f"unknown law {law!r}") from None
    if pairs is None and isinstance(groups, dict):
        pairs = list(groups.items())
    if pairs is not None:
        for prefix, cls in pairs:
            if "<name>" in prefix:
                head, tail = prefix.split("<name>", 1)
                names = {k[len(head):].split(".", 1)[0] for k in params if k.startswith(head) and "." in k[len(head):]}
                out += [(head + n + tail, cls) for n in sorted(names)]
            else:
                out.append((prefix, cls))
        return out, True
    for obj in vars(mod).values():
        if isinstance(obj, type) and dataclasses.is_dataclass(obj) and obj.__module__ == mod.__name__:
            out.append(("", obj))
    return out, False


def validate_against_groups(spec: NodeSpec, params: Mapping[str, Any], path: str) -> None:
    """Build each parameter dataclass of the node from ``params`` and check its rules (bounds, choices).

    Raises:
        ScenarioError: a value breaks its rule; names the node's parameter and the reason.
    """
    groups, complete = param_groups(spec.python_module, params)
    if not complete:
        return
    for prefix, cls in groups:
        names = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k[len(prefix):]: (tuple(v) if isinstance(v, list) else v) for k, v in params.items()
                  if k.startswith(prefix) and k[len(prefix):] in names}
        try:
            obj = cls(**kwargs)
            validate_fields(obj)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"{path}: key '{spec.name}.parameters': {prefix}{exc}".replace(
                f"{prefix}'", f"'{prefix}")) from None


def coerce_parameters(spec: NodeSpec, path: str, defaults: Mapping[str, Any] | None = None,
                      warnings: list[str] | None = None) -> dict[str, Any]:
    """Parameters as the node declares them: ints become floats where the default is a float.

    ``defaults`` (from the node's parameter dataclass) lets a wrong type (a string for a number)
    fail here, before anything starts, instead of in the node; a parameter the node does not
    declare is reported in ``warnings``. Empty lists are left out (ROS
    cannot type an empty list; the node's default applies).

    Raises:
        ScenarioError: a value's type does not match the node's declared parameter.
    """
    chk = _Checker(path)
    complete = False
    if defaults is None:
        try:
            defaults, complete = _param_defaults(spec.python_module, spec.parameters)
        except ScenarioError as exc:
            raise chk.fail(f"{spec.name}.parameters.law", str(exc)) from None
    out: dict[str, Any] = {}
    for k, v in spec.parameters.items():
        key = f"{spec.name}.parameters.{k}"
        if complete and k not in defaults and k not in ALWAYS_ALLOWED and warnings is not None:
            # not an error: ROS ignores undeclared overrides, and a scenario may carry the gains of
            # a law selected with --set; but a typo should not pass silently
            close = [d for d in defaults if d.split(".")[-1] == k.split(".")[-1] or d.startswith(k.split(".")[0] + ".")]
            hint = f" (declared: {', '.join(sorted(close)[:6])})" if close else ""
            warnings.append(f"{path}: key '{key}': not declared by {spec.python_module}"
                            f"{' for law ' + repr(spec.parameters['law']) if 'law' in spec.parameters else ''}"
                            f", ignored{hint}")
        if isinstance(v, list) and not v:
            continue
        if k in defaults:
            d = defaults[k]
            if isinstance(d, bool):
                if not isinstance(v, bool):
                    raise chk.fail(key, f"expected true or false, got {v!r}")
            elif isinstance(d, float):
                v = chk.number(v, key)
            elif isinstance(d, int):
                chk.integer(v, key)
            elif isinstance(d, str):
                if not isinstance(v, str):
                    raise chk.fail(key, f"expected a string, got {v!r} ({_type_name(v)})")
            elif isinstance(d, tuple):
                if not isinstance(v, list):
                    raise chk.fail(key, f"expected a list, got {v!r} ({_type_name(v)})")
                numeric = not d or all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in d)
                floaty = not d or any(isinstance(x, float) for x in d)
                if numeric and floaty:
                    v = [chk.number(x, f"{key}[{i}]") for i, x in enumerate(v)]
                elif d and all(isinstance(x, str) for x in d) and not all(isinstance(x, str) for x in v):
                    raise chk.fail(key, f"expected a list of strings, got {v!r}")
        out[k] = v
    if complete:
        validate_against_groups(spec, out, path)
    return out


def launch_parameters(scenario: Scenario, spec: NodeSpec, n_recorded_subscribers: int) -> dict[str, Any]:
    """The parameters handed to a node: its own, plus ``robot`` and (sim) ``expected_subscribers``,
    ``max_time_s`` = duration and ``at_max_time: idle``; a controller gets its simulator's rate
    (``control_rate_hz``) and start (``gains_q0``) unless it sets them."""
    params = dict(spec.parameters)
    params.setdefault("robot", scenario.robot)
    if spec.module == "sim" and "expected_subscribers" not in params:
        params["expected_subscribers"] = expected_joint_state_subscribers(scenario) + n_recorded_subscribers
    if spec.module == "sim" and "max_time_s" not in params:
        # the sim itself stops at the duration, so a run holds exactly `duration` of sim time even if
        # the launcher hears /clock late; the launcher then ends the run
        params["max_time_s"] = float(scenario.duration)
        params.setdefault("at_max_time", "idle")
    if spec.module == "controller":
        # the gains are derived for (and checked at) the simulator's rate and start in the same namespace
        ns = spec.namespace.strip("/")
        sim = next((n for n in scenario.nodes if n.module == "sim" and n.namespace.strip("/") == ns), None)
        if sim is not None:
            params.setdefault("control_rate_hz", float(sim.parameters.get("rate_hz", 1000.0)))
            start = sim.parameters.get("initial_position")
            if start:
                params.setdefault("gains_q0", [float(v) for v in start])
    return params


def expected_joint_state_subscribers(scenario: Scenario) -> int:
    """Scenario nodes (not the recorder) that subscribe ``/joint_states``."""
    return sum(1 for n in scenario.nodes if n.joint_states_subscriber and n.module != "sim")


def params_file_text(fq_name: str, params: Mapping[str, Any]) -> str:
    """A ROS 2 parameters file (``node: ros__parameters: ...``) for one node."""
    return yaml.safe_dump({fq_name: {"ros__parameters": dict(params)}}, default_flow_style=None, sort_keys=True)


# --- rc2 scenarios ------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="rc2 scenarios",
                                 description="List (and check) the scenarios in config/scenarios.")
    ap.add_argument("--check", action="store_true", help="validate every scenario; exit 1 if one is invalid")
    args = ap.parse_args(argv)
    status = 0
    for name in available_scenarios():
        try:
            sc = load_scenario(name, check_modules=args.check)
            first = sc.description.splitlines()[0] if sc.description else ""
            line = f"{name:48s} {sc.robot:12s} {sc.duration:6.1f} s  {first}"
        except ScenarioError as exc:
            line = f"{name:48s} INVALID: {exc}"
            status = 1
        sys.stdout.write(line.rstrip() + "\n")
    return status if args.check else 0
