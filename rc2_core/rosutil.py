"""Shared plumbing for rc2's rclpy nodes: time stamps, QoS, parameters, diagnostics, main().

Nodes stay thin: they declare a frozen parameter dataclass, wire topics to pure code, and run
through :func:`run_node`. Nothing here contains an algorithm.
"""

from __future__ import annotations

import dataclasses
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rc2_core.params import param, validate_fields

__all__ = ["param", "validate_fields"]  # re-exported for node modules

# --- time ---------------------------------------------------------------------------------------


def stamp_to_s(stamp: TimeMsg) -> float:
    """builtin_interfaces/Time -> float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def s_to_stamp(t_s: float) -> TimeMsg:
    """float seconds -> builtin_interfaces/Time, rounded to the nearest nanosecond."""
    ns = round(t_s * 1e9)
    msg = TimeMsg()
    msg.sec, msg.nanosec = divmod(ns, 1_000_000_000)
    return msg


def fq_node_name(name: str, namespace: str) -> str:
    """Fully qualified node name from a graph query's (name, namespace): ``/ns/name`` or ``/name``."""
    return namespace.rstrip("/") + "/" + name


def clip_text(text: str, limit: int = 200) -> str:
    """``text`` cut to ``limit`` characters (for logs and /diagnostics: a 1 MB joint name is not echoed whole)."""
    return text if len(text) <= limit else f"{text[:limit]}... [{len(text)} characters]"


def stamp_ns_to_msg(ns: int) -> TimeMsg:
    """integer nanoseconds -> builtin_interfaces/Time (exact)."""
    msg = TimeMsg()
    msg.sec, msg.nanosec = divmod(int(ns), 1_000_000_000)
    return msg


def stamp_ns(stamp: TimeMsg) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact; use it to match lockstep stamps)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


# --- QoS ----------------------------------------------------------------------------------------

# State and command streams: reliable, deep enough that an integrating subscriber (momentum
# residual, recorder) never loses a sample while it is briefly slower than the publisher.
STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Derived streams a bag must hold from their first sample (residual, estimates): like STATE_QOS, and
# transient-local, so that a recorder that discovers the topic a little late still gets the first
# samples (up to the depth).
RECORDED_STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Latched (last value kept for late joiners): /collision/detected, trajectories, goals.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# The simulator's camera (camera/image_raw, camera/camera_info, camera/depth/image_raw): reliable and
# transient-local, so that a feature extractor or recorder that matched a little after the first
# images still gets them; 30 deep (1.2 s at 25 Hz, about 28 MB at 640x480 rgb8).
CAMERA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=30,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# What an image subscriber asks for, by name: ``simulator`` (CAMERA_QOS: gets the first images of rc2's
# simulator), ``reliable`` (volatile, 10 deep: any reliable camera) or ``sensor_data`` (best effort, 5
# deep: most camera drivers). A transient-local reader cannot match a volatile publisher, and a reliable
# one no best-effort publisher, so a node fed by another camera says which.
IMAGE_QOS_CHOICES = ("simulator", "reliable", "sensor_data")


def image_qos(name: str) -> QoSProfile:
    """The subscription QoS named by an ``image_qos`` parameter (:data:`IMAGE_QOS_CHOICES`)."""
    if name == "simulator":
        return CAMERA_QOS
    if name == "reliable":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
    if name == "sensor_data":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    raise ValueError(f"image_qos: {name!r} is not one of {list(IMAGE_QOS_CHOICES)}")


# /clock: best-effort would be conventional, but reliable keeps use_sim_time nodes consistent.
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE
)


# --- parameters ---------------------------------------------------------------------------------


class ParameterError(ValueError):
    """A node parameter is invalid; the message names the node, the parameter and the reason."""


def _descriptor(f: dataclasses.Field[Any], dynamic_group: bool = False, note: str = "") -> ParameterDescriptor:
    dynamic = dynamic_group or bool(f.metadata.get("dynamic", False))
    d = ParameterDescriptor(description=str(f.metadata.get("description", "")) + note
                            + (" (changeable at run time)" if dynamic else " (read-only)"),
                            read_only=not dynamic)
    low, high = f.metadata.get("low"), f.metadata.get("high")
    default = f.default
    if low is not None and high is not None and not isinstance(default, (tuple, list, bool)):
        if isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
        elif isinstance(default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    if f.metadata.get("choices") is not None:
        d.additional_constraints = f"one of {list(f.metadata['choices'])}"
    return d


_EMPTY_ARRAY_TYPES = {"str": Parameter.Type.STRING_ARRAY, "int": Parameter.Type.INTEGER_ARRAY,
                      "bool": Parameter.Type.BOOL_ARRAY}


def _ros_default(value: Any, annotation: Any = "") -> Any:
    if isinstance(value, tuple):
        if not value:  # empty list: declare typed by the field's element type (tuple[str, ...] -> string array)
            element = str(annotation).replace(" ", "").removeprefix("tuple[").split(",")[0].split("]")[0]
            return _EMPTY_ARRAY_TYPES.get(element, Parameter.Type.DOUBLE_ARRAY)
        return list(value)
    return value


def _coerce_float_overrides(node: Node, cls: type[Any], prefix: str) -> None:
    """Integer overrides of float parameters (``kp: [100]`` in YAML) become floats before declaring
    (rclpy would refuse an integer for a parameter declared with a float default)."""
    overrides = node._parameter_overrides
    for f in dataclasses.fields(cls):
        name = prefix + f.name
        if name not in overrides:
            continue
        value = overrides[name].value
        d = f.default
        floaty = isinstance(d, float) or (isinstance(d, tuple) and (
            isinstance(d[0], float) if d else _ros_default(d, f.type) == Parameter.Type.DOUBLE_ARRAY))
        if not floaty or isinstance(value, bool):
            continue
        if isinstance(value, int):
            overrides[name] = Parameter(name, value=float(value))
        elif isinstance(value, (list, tuple)) and value and all(
                isinstance(v, int) and not isinstance(v, bool) for v in value):
            overrides[name] = Parameter(name, value=[float(v) for v in value])


def declare_params(node: Node, cls: type[Any], prefix: str = "", dynamic: bool = False,
                   notes: Mapping[str, str] | None = None) -> Any:
    """Declare every field of the frozen dataclass ``cls`` as a ROS parameter and build it.

    ``notes`` (field name -> text) are appended to those fields' descriptions (e.g. how a node fills
    a value the user does not give).

    Fields are read-only unless their :func:`param` says ``dynamic``, or ``dynamic`` makes the whole
    group changeable at run time (the node then applies changes through :func:`watch_params`).

    Raises:
        ParameterError: a value has the wrong type or breaks its rule; names node and parameter.
    """
    values: dict[str, Any] = {}
    _coerce_float_overrides(node, cls, prefix)
    for f in dataclasses.fields(cls):
        name = prefix + f.name
        if f.default is dataclasses.MISSING:
            raise TypeError(f"parameter field '{f.name}' of {cls.__name__} needs a default")
        default = f.default
        try:
            node.declare_parameter(name, _ros_default(default, f.type),
                                   _descriptor(f, dynamic, (notes or {}).get(f.name, "")))
            try:
                value = node.get_parameter(name).value
            except ParameterUninitializedException:  # empty-list default and no override
                value = default
        except Exception as exc:  # rclpy raises several types for bad overrides
            raise ParameterError(f"node '{node.get_name()}': parameter '{name}': {exc}") from exc
        if isinstance(default, tuple):
            value = tuple(value) if value is not None else ()
        elif isinstance(default, float) and isinstance(value, int):
            value = float(value)
        values[f.name] = value
    try:
        obj = cls(**values)
        validate_fields(obj)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"node '{node.get_name()}': invalid parameters: {exc}") from exc
    return obj


def watch_params(node: Node, cls: type[Any], prefix: str, current: Callable[[], Any],
                 apply: Callable[[Any], None]) -> None:
    """Apply run-time changes of the dynamic fields of the parameter group ``prefix`` after validation.

    A SetParameters request naming fields of this group builds the group's new dataclass from the
    current one, validates it (:func:`validate_fields`) and calls ``apply(new)``, which may raise
    ValueError to refuse it (e.g. gains a law rejects); a refusal is the SetParameters result's reason,
    and nothing changes. Read-only fields are refused by rclpy itself (their descriptors say so).
    """
    from rcl_interfaces.msg import SetParametersResult

    names = {prefix + f.name: f for f in dataclasses.fields(cls)}

    def on_set(params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, Any] = {}
        for prm in params:
            f = names.get(prm.name)
            if f is None:
                continue
            value = prm.value
            if isinstance(f.default, tuple):
                value = tuple(value) if value is not None else ()
                if f.default and isinstance(f.default[0], float):
                    value = tuple(float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value)
            elif isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            changes[f.name] = value
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = dataclasses.replace(current(), **changes)
            validate_fields(new)
            apply(new)
        except (TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=clip_text(f"{prefix}{exc}"))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)


# --- diagnostics and throttled logs --------------------------------------------------------------


class Throttle:
    """True at most once per ``period_s`` of wall time per key (for throttled error logs)."""

    def __init__(self, period_s: float = 2.0) -> None:
        self.period_s = period_s
        self._last: dict[str, float] = {}
        self.counts: dict[str, int] = {}

    def __call__(self, key: str) -> bool:
        self.counts[key] = self.counts.get(key, 0) + 1
        now = time.monotonic()
        if now - self._last.get(key, -1e18) >= self.period_s:
            self._last[key] = now
            return True
        return False


def report_rejection(log: Any, throttle: Throttle, diag: Diagnostics, key: str, text: str, count: int,
                     t_s: float = 0.0) -> None:
    """A rejected message: throttled error log (per ``key``) and a ``/diagnostics`` entry; the node carries on.

    Args:
        log: the node's logger.
        throttle: the node's :class:`Throttle` (its per-key counts are shown in the log line).
        diag: the node's :class:`Diagnostics`.
        key: kind of rejection (throttling key and diagnostics message).
        text: what was wrong, for a person.
        count: the node's total of rejected messages so far.
        t_s: sim time of the rejection [s].
    """
    text = clip_text(text)
    if throttle(key):
        log.error(f"{text} (rejected; {throttle.counts[key]} so far)")
    diag.update(rejected=count, last_rejected=text)
    diag.set("warn", f"rejected input: {key}", t_s)


LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR,
          "stale": DiagnosticStatus.STALE}


class Diagnostics:
    """Publishes ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) for one node.

    Call :meth:`set` to change the status (published at once when level or message changes) and
    :meth:`tick` from the node's loop with the current sim time to republish about once per
    ``period_s`` of that time.
    """

    def __init__(self, node: Node, hardware_id: str = "", period_s: float = 1.0) -> None:
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._name = f"{node.get_name()}"
        self._hw = hardware_id
        self._period_s = period_s
        self._last_pub_t: float | None = None
        self.level = "ok"
        self.message = "ok"
        self.values: dict[str, str] = {}

    def set(self, level: str, message: str, t_s: float = 0.0, **values: Any) -> None:
        changed = (level, message) != (self.level, self.message)
        self.level, self.message = level, message
        self.values.update({k: str(v) for k, v in values.items()})
        if changed:
            self.publish(t_s)

    def update(self, **values: Any) -> None:
        self.values.update({k: str(v) for k, v in values.items()})

    def tick(self, t_s: float) -> None:
        if self._last_pub_t is None or t_s - self._last_pub_t >= self._period_s or t_s < self._last_pub_t:
            self.publish(t_s)

    def publish(self, t_s: float) -> None:
        self._last_pub_t = t_s
        arr = DiagnosticArray()
        arr.header.stamp = s_to_stamp(t_s)
        st = DiagnosticStatus(level=LEVELS[self.level], name=self._name, message=self.message,
                              hardware_id=self._hw)
        st.values = [KeyValue(key=k, value=v) for k, v in sorted(self.values.items())]
        arr.status = [st]
        self._pub.publish(arr)


def subscribe_stream(node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None]) -> list[Any]:
    """Two readers of one per-step stream, volatile and transient-local (:data:`STATE_QOS`,
    :data:`RECORDED_STREAM_QOS`), with the same callback, which must ignore a stamp it has already seen.

    The transient-local reader gets from a transient-local publisher (the simulator's and the controller's
    per-step streams) what was published before it matched; a volatile publisher (a user's driver,
    ``ros2 topic pub``) cannot match a transient-local reader and is heard by the volatile one.
    """
    return [node.create_subscription(msg_type, topic, callback, qos) for qos in (STATE_QOS, RECORDED_STREAM_QOS)]


# --- main() -------------------------------------------------------------------------------------


#: set by :func:`run_node`'s SIGINT handler: a conversion error raised while a SIGINT was being handled is
#: the interrupt, not a fault
_SIGINT_SEEN = threading.Event()


def _on_sigint(_signum: int, _frame: Any) -> None:
    _SIGINT_SEEN.set()
    raise KeyboardInterrupt


def run_node(make_node: Callable[[], Node], argv: Sequence[str] | None = None,
             spin: Callable[[Node], int | None] | None = None) -> int:
    """Standard node ``main``: init, build, spin, exit cleanly on SIGINT/SIGTERM.

    ``make_node`` may raise ParameterError (or another ValueError) for a bad configuration: it is
    printed as one clear line and the process exits with status 2 without a traceback.
    ``spin`` replaces ``rclpy.spin`` for nodes that run their own loop; an int it returns is the
    exit status (a run that could not do its job exits non-zero).
    """
    args = list(sys.argv if argv is None else argv)
    # Python's SIGINT behaviour (KeyboardInterrupt), recorded: rclpy's handler chains to it
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is \
            signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)
    rclpy.init(args=args)
    node: Node | None = None
    status = 0
    try:
        node = make_node()
        if spin is None:
            rclpy.spin(node)
        else:
            result = spin(node)
            status = result if isinstance(result, int) else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        sys.stderr.write(f"error: {exc}\n")
        status = 2
    except RuntimeError:
        # A SIGINT that lands while rclpy converts a taken message raises "Unable to convert call
        # argument" from pybind11 instead of KeyboardInterrupt (seen under load, cf.
        # ros/joint_state_publisher#117): a clean shutdown when the context is already going down or a
        # SIGINT was handled (rclpy's handler does not shut the context down at once: two launched nodes
        # exited 1 that way in one run, SIGINTed while messages still flowed).
        if rclpy.ok() and not _SIGINT_SEEN.is_set():  # type: ignore[attr-defined]
            raise
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            # a node that could not do its whole job (a recorder that lost messages) says so in its status
            late = getattr(node, "exit_status", 0)
            if status == 0 and isinstance(late, int) and late != 0:
                status = late
            node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]
    return status
