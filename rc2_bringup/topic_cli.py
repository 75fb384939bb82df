"""``rc2 topic list | info | echo | pub | hz``: the ``ros2 topic`` verbs, for a graph without ros2cli.

Syntax and output follow ``ros2 topic`` (Jazzy) where they apply::

    rc2 topic list [-t] [-c] [--include-hidden-topics]
    rc2 topic info /joint_states [-v]
    rc2 topic echo /joint_states [sensor_msgs/msg/JointState] [--once] [-n N] [--timeout S]
    rc2 topic pub /joint_commands sensor_msgs/msg/JointState "{name: [joint1], effort: [1.0]}" [--once] [-r RATE]
    rc2 topic hz /clock [--window N] [--duration S]

``echo`` prints each message as YAML followed by ``---``; ``pub`` takes the message as YAML (a
``builtin_interfaces/Time`` field may be given as ``now``). The node used by these tools is hidden
(its name starts with ``_``). Discovery is direct (no daemon): the tools wait up to ``--spin-time``
seconds for the graph to settle. ``--timeout`` / ``--duration`` are rc2 additions for scripts.
"""

from __future__ import annotations

import argparse
import array
import importlib
import itertools
import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import yaml

# Discovery of a fresh participant on localhost takes 0.1-1 s, several seconds on a loaded machine.
# Waits for something named (a topic, a node) end as soon as it is found; lists end once stable.
DEFAULT_SPIN_TIME_S = 5.0


class ToolError(Exception):
    """A user error of a CLI tool (bad type name, bad message YAML): printed as one line, status 1."""


# --- message helpers (rosidl_runtime_py is not installed) -----------------------------------------


def get_message(type_name: str) -> Any:
    """``pkg/msg/Name`` (or ``pkg/Name``) -> message class.

    Raises:
        ToolError: malformed name or unknown type.
    """
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ToolError(f"The passed message type '{type_name}' is invalid")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ToolError(f"The message type '{type_name}' is invalid") from exc


def message_to_ordereddict(msg: Any) -> dict[str, Any]:
    """A message as nested dicts and lists, fields in definition order."""
    out: dict[str, Any] = {}
    for name in msg.get_fields_and_field_types():
        out[name] = _to_plain(getattr(msg, name))
    return out


def _to_plain(value: Any) -> Any:
    if hasattr(value, "get_fields_and_field_types"):
        return message_to_ordereddict(value)
    if isinstance(value, (list, tuple, array.array)) or type(value).__module__ == "numpy":
        if hasattr(value, "tolist") and not isinstance(value, (list, tuple)):
            value = value.tolist()
        return [_to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def message_to_yaml(msg: Any) -> str:
    """Like ``rosidl_runtime_py.message_to_yaml`` (what ``ros2 topic echo`` prints)."""
    return yaml.dump(message_to_ordereddict(msg), allow_unicode=True, default_flow_style=False, sort_keys=False)


_FLOAT_TYPES = {"float", "double"}
_INT_TYPES = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "byte", "octet", "char"}


def _base_type(field_type: str) -> str:
    t = field_type
    if t.startswith("sequence<"):
        t = t[len("sequence<"):].split(",")[0].rstrip(">")
    return t.split("[")[0]


def set_message_fields(msg: Any, values: Any, where: str = "") -> None:
    """Fill ``msg`` from a mapping as parsed from YAML (``ros2 topic pub`` semantics).

    Raises:
        ToolError: unknown field or a value of the wrong kind, naming the field.
    """
    if values is None:
        return
    if not isinstance(values, dict):
        raise ToolError(f"{where or 'message'}: expected a mapping of fields, got {values!r}")
    types = msg.get_fields_and_field_types()
    for key, value in values.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in types:
            raise ToolError(f"{path}: no such field in {type(msg).__name__} (fields: {', '.join(types)})")
        ftype = types[key]
        current = getattr(msg, key)
        try:
            if hasattr(current, "get_fields_and_field_types"):
                if value == "now" and type(current).__name__ == "Time":
                    ns = time.time_ns()
                    current.sec, current.nanosec = divmod(ns, 1_000_000_000)
                else:
                    set_message_fields(current, value, path)
                continue
            base = _base_type(ftype)
            is_seq = ftype.startswith("sequence<") or ftype.endswith("]")
            if is_seq:
                if not isinstance(value, list):
                    raise ToolError(f"{path}: expected a list, got {value!r}")
                if "/" in base:  # sequence of messages
                    cls = get_message(base)
                    items = []
                    for i, v in enumerate(value):
                        m = cls()
                        set_message_fields(m, v, f"{path}[{i}]")
                        items.append(m)
                    setattr(msg, key, items)
                    continue
                value = [_convert(base, v, path) for v in value]
            else:
                value = _convert(base, value, path)
            setattr(msg, key, value)
        except (AssertionError, TypeError, ValueError) as exc:
            raise ToolError(f"{path}: invalid value {value!r} for {ftype}: {exc}") from exc


def _convert(base: str, v: Any, path: str) -> Any:
    if base in _FLOAT_TYPES:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ToolError(f"{path}: expected a number, got {v!r}")
        return float(v)
    if base in _INT_TYPES:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ToolError(f"{path}: expected an integer, got {v!r}")
        return v
    if base == "boolean":
        if not isinstance(v, bool):
            raise ToolError(f"{path}: expected true or false, got {v!r}")
        return v
    if base.startswith("string") or base.startswith("wstring"):
        return str(v)
    return v


# --- a short-lived CLI node ----------------------------------------------------------------------


@contextmanager
def cli_node(name: str = "topic") -> Iterator[Any]:
    """A hidden rclpy node for one CLI command; shuts rclpy down afterwards."""
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    # no rclpy signal handlers: SIGTERM stays a Python exception (rc2_bringup.cliexit), so that
    # the node is destroyed here and the command exits quietly with 143
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    node = Node(f"_rc2_{name}_{os.getpid()}", start_parameter_services=False)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()  # type: ignore[attr-defined]


def sleep_spin(node: Any, until: float, step_s: float = 0.02) -> None:
    """Spin ``node`` until the monotonic clock reaches ``until``."""
    import rclpy

    while time.monotonic() < until:
        rclpy.spin_once(node, timeout_sec=max(0.0, min(step_s, until - time.monotonic())))


def spin_until(node: Any, done: Callable[[], bool], timeout_s: float | None, step_s: float = 0.02) -> bool:
    """Spin ``node`` until ``done()`` or ``timeout_s`` (None: forever); True if done."""
    import rclpy

    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    while not done():
        if deadline is not None and time.monotonic() >= deadline:
            return False
        rclpy.spin_once(node, timeout_sec=step_s)
    return True


def graph_complete(node: Any) -> bool:
    """Whether the graph that ``node`` knows is self-consistent, i.e. discovery has caught up.

    Node names arrive over ``ros_discovery_info`` and endpoints over DDS endpoint discovery, at
    different times under load. The graph is taken as complete when every known node has at least
    one known publisher (each rclpy/rclcpp node publishes ``/rosout`` and ``/parameter_events``) and
    every node that owns a known publisher or subscription is in the node list. A graph of this
    node alone is never complete: that is what a discovery that has not happened yet looks like
    (then the full spin time is waited).
    """
    names = {(ns.rstrip("/") + "/" + n) for n, ns in node.get_node_names_and_namespaces()}
    me = getattr(node, "get_fully_qualified_name", lambda: None)()
    if not names - {me}:
        return False
    for full in names:
        ns, _, name = full.rpartition("/")
        try:
            if not node.get_publisher_names_and_types_by_node(name, ns or "/"):
                return False
        except Exception:  # the node left between the two calls
            return False
    for topic, _types in node.get_topic_names_and_types():
        for info in (*node.get_publishers_info_by_topic(topic), *node.get_subscriptions_info_by_topic(topic)):
            owner = info.node_namespace.rstrip("/") + "/" + info.node_name
            if owner not in names:  # includes "_NODE_NAME_UNKNOWN_": its discovery info is still due
                return False
    return True


def settle_graph(node: Any, query: Callable[[], Any], spin_time_s: float, stable_s: float = 0.5,
                 until: Callable[[Any], bool] | None = None, min_s: float = 1.0,
                 complete: Callable[[], bool] | None = None,
                 spin: Callable[[float], None] | None = None) -> Any:
    """Spin while discovery goes on and return ``query()``.

    With ``until``: as soon as ``until(query())`` holds (at most ``spin_time_s``). Without: once
    the answer has not changed for ``stable_s`` after at least ``min_s`` and the graph is
    ``complete()`` (default :func:`graph_complete`), at most ``spin_time_s``. A fixed spin time
    alone (ros2cli's ``--spin-time``) gives partial lists on a loaded machine; a stable, consistent
    answer does not.
    """
    if spin is None:
        import rclpy

        def spin(timeout: float) -> None:
            rclpy.spin_once(node, timeout_sec=timeout)

    if complete is None:
        def complete() -> bool:
            return graph_complete(node)

    t0 = time.monotonic()
    deadline = t0 + spin_time_s
    last = query()
    last_change = t0
    while time.monotonic() < deadline:
        if until is not None and until(last):
            break
        spin(0.05)
        now = query()
        if now != last:
            last, last_change = now, time.monotonic()
        elif (until is None and time.monotonic() - t0 >= min_s and time.monotonic() - last_change >= stable_s
              and complete()):
            break
    return last


def _hidden(name: str) -> bool:
    return any(part.startswith("_") for part in name.split("/") if part)


def topic_types(node: Any, topic: str) -> list[str]:
    return [types for name, types in node.get_topic_names_and_types() if name == topic for types in types]


def resolve_topic(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def qos_for_publishers(node: Any, topic: str, depth: int = 100) -> Any:
    """A subscription QoS compatible with every current publisher (as ``ros2 topic echo`` adapts)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def wait_for_type(node: Any, topic: str, timeout_s: float | None) -> str | None:
    warned = False
    t0 = time.monotonic()
    found: list[str] = []

    def have() -> bool:
        nonlocal warned
        found[:] = topic_types(node, topic)
        if not found and not warned and time.monotonic() - t0 > 2.0:
            sys.stderr.write(f"WARNING: topic [{topic}] does not appear to be published yet\n")
            warned = True
        return bool(found)

    if not spin_until(node, have, timeout_s):
        return None
    return found[0]


# --- verbs ----------------------------------------------------------------------------------------


def cmd_list(args: argparse.Namespace) -> int:
    with cli_node() as node:
        topics = settle_graph(node, lambda: sorted((n, tuple(t)) for n, t in node.get_topic_names_and_types()),
                              args.spin_time)
    topics = [(n, t) for n, t in topics if args.include_hidden_topics or not _hidden(n)]
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    topic = resolve_topic(args.topic)
    with cli_node() as node:
        settle_graph(node, lambda: topic_types(node, topic), args.spin_time, until=bool)
        settle_graph(node, lambda: (node.count_publishers(topic), node.count_subscribers(topic)), args.spin_time)
        types = topic_types(node, topic)
        if not types:
            sys.stderr.write(f"Unknown topic '{topic}'\n")
            return 1
        pubs = node.get_publishers_info_by_topic(topic)
        subs = node.get_subscriptions_info_by_topic(topic)
        # as ros2 topic info: one line each; with -v a blank line after each block, and each
        # endpoint as rclpy's TopicEndpointInfo text (QoS durations print "Infinite")
        end = "\n\n" if args.verbose else "\n"
        print(f"Type: {types[0] if len(types) == 1 else types}", end=end)
        print(f"Publisher count: {len(pubs)}", end=end)
        for info in pubs if args.verbose else []:
            print(info, end=end)
        print(f"Subscription count: {len(subs)}", end=end)
        for info in subs if args.verbose else []:
            print(info, end=end)
    return 0


def add_qos_arguments(p: argparse.ArgumentParser, default_profile: str) -> None:
    """ros2cli's ``--qos-*`` flags (short keys as rclpy names them)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSPresetProfiles, ReliabilityPolicy

    p.add_argument("--qos-profile", choices=QoSPresetProfiles.short_keys(), default=default_profile,
                   help="Quality of service preset profile (default: %(default)s)")
    p.add_argument("--qos-depth", metavar="N", type=int, default=None, help="Queue size setting")
    p.add_argument("--qos-history", choices=HistoryPolicy.short_keys(), default=None, help="History of samples")
    p.add_argument("--qos-reliability", choices=ReliabilityPolicy.short_keys(), default=None, help="Reliability")
    p.add_argument("--qos-durability", choices=DurabilityPolicy.short_keys(), default=None, help="Durability")
    p.add_argument("--qos-liveliness", choices=LivelinessPolicy.short_keys(), default=None, help="Liveliness")
    p.add_argument("--qos-liveliness-lease-duration-seconds", type=float, default=None,
                   help="Liveliness lease duration [s]")


def qos_from_args(args: argparse.Namespace) -> Any | None:
    """The profile the ``--qos-*`` flags ask for, or None when none was given (then: adapt)."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSPresetProfiles, ReliabilityPolicy

    keys = ("qos_depth", "qos_history", "qos_reliability", "qos_durability", "qos_liveliness",
            "qos_liveliness_lease_duration_seconds")
    if all(getattr(args, k, None) is None for k in keys):
        return None
    q = QoSPresetProfiles.get_from_short_key(args.qos_profile)
    if args.qos_history is not None:
        q.history = HistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability is not None:
        q.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability is not None:
        q.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    if args.qos_liveliness is not None:
        q.liveliness = LivelinessPolicy.get_from_short_key(args.qos_liveliness)
    if args.qos_liveliness_lease_duration_seconds is not None:
        q.liveliness_lease_duration = Duration(nanoseconds=int(args.qos_liveliness_lease_duration_seconds * 1e9))
    if args.qos_depth is not None:
        q.depth = args.qos_depth
    return q


def adapted_qos(node: Any, topic: str, profile: str) -> Any:
    """``profile`` with reliability and durability lowered to what every publisher offers (ros2cli)."""
    from rclpy.qos import DurabilityPolicy, QoSPresetProfiles, ReliabilityPolicy

    q = QoSPresetProfiles.get_from_short_key(profile)
    infos = node.get_publishers_info_by_topic(topic)
    if not infos:
        return q
    q.reliability = (ReliabilityPolicy.RELIABLE if all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                                                       for i in infos) else ReliabilityPolicy.BEST_EFFORT)
    q.durability = (DurabilityPolicy.TRANSIENT_LOCAL if all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos) else DurabilityPolicy.VOLATILE)
    return q


def _filter_fn(expr: str | None) -> Callable[[Any], bool] | None:
    """``--filter 'm.data == "x"'``: a Python expression of ``m``, as ros2cli evaluates it."""
    if not expr:
        return None
    try:
        code = compile(expr, "<--filter>", "eval")
    except SyntaxError as exc:
        raise ToolError(f"invalid --filter expression {expr!r}: {exc.msg}") from exc

    def fn(m: Any) -> bool:
        return bool(eval(code, {"__builtins__": __builtins__, "math": math}, {"m": m}))

    return fn


def cmd_echo(args: argparse.Namespace) -> int:
    from rc2_bringup import msgfmt

    topic = resolve_topic(args.topic)
    limit = 1 if args.once else args.times
    truncate = None if args.full_length else args.truncate_length
    field = [f for f in (args.field or "").split(".") if f] or None
    if args.field is not None and not field:
        raise ToolError(f"Invalid field value '{args.field}'")
    keep = _filter_fn(args.filter_expr)
    with cli_node("echo") as node:
        type_name = args.type or wait_for_type(node, topic, args.timeout)
        if type_name is None:
            sys.stderr.write(f"timeout: no publisher of {topic} within {args.timeout} s\n")
            return 1
        cls = get_message(type_name)
        got = 0

        def on_msg(msg: Any) -> None:
            nonlocal got
            if limit is not None and got >= limit:
                return
            value: Any = msg
            for part in field or []:
                try:
                    value = getattr(value, part)
                except AttributeError as exc:
                    raise ToolError(f"Invalid field '{'.'.join(field or [])}': {exc}") from exc
            if keep is not None and not keep(value):
                return
            got += 1
            ftype = msgfmt.field_type_of(msg, field) if field else None
            if args.csv:
                sys.stdout.write(msgfmt.to_csv(value, ftype, truncate, args.no_arr, args.no_str) + "\n")
            elif msgfmt._is_msg(value):
                text = msgfmt.to_yaml(value, ftype, truncate, args.no_arr, args.no_str, args.flow_style)
                sys.stdout.write(text + "---\n")
            else:  # a plain field, printed as its value (arrays as lists), as ros2 topic echo --field
                sys.stdout.write(f"{msgfmt.to_plain(value, ftype, truncate, args.no_arr, args.no_str)}\n---\n")
            sys.stdout.flush()

        # give publishers a moment to be discovered so that the QoS can be matched to them
        spin_until(node, lambda: node.count_publishers(topic) > 0, min(args.spin_time, args.timeout or 1e9))
        qos = qos_from_args(args) or adapted_qos(node, topic, args.qos_profile)
        node.create_subscription(cls, topic, on_msg, qos)
        try:
            ok = spin_until(node, lambda: limit is not None and got >= limit, args.timeout)
        except KeyboardInterrupt:
            return 0
        if not ok and args.timeout is not None and got == 0:
            sys.stderr.write(f"timeout: no message on {topic} within {args.timeout} s\n")
            return 1
    return 0


def cmd_type(args: argparse.Namespace) -> int:
    topic = resolve_topic(args.topic)
    with cli_node() as node:
        types = settle_graph(node, lambda: topic_types(node, topic), args.spin_time, until=bool)
    if not types:
        sys.stderr.write(f"Unknown topic '{topic}'\n")
        return 1
    for t in types:
        print(t)
    return 0


def cmd_find(args: argparse.Namespace) -> int:
    with cli_node() as node:
        topics = settle_graph(node, lambda: sorted((n, tuple(t)) for n, t in node.get_topic_names_and_types()),
                              args.spin_time)
    want = args.topic_type
    if want.count("/") == 1:
        want = want.replace("/", "/msg/")
    found = [n for n, types in topics if want in types and (args.include_hidden_topics or not _hidden(n))]
    if args.count_topics:
        print(len(found))
    else:
        for n in found:
            print(n)
    return 0


def _bytes_text(n: float, unit: str) -> str:
    """ros2 topic bw's units: whole bytes, or kB / MB (10^3, 10^6) with two decimals."""
    if unit == "B":
        return f"{n:.0f} B"
    return f"{n / (1e3 if unit == 'KB' else 1e6):.2f} {unit}"


def _windowed(args: argparse.Namespace, on_raw: Callable[[Any, Any], None], report: Callable[[], None],
              node: Any, topic: str, raw: bool) -> int:
    type_name = wait_for_type(node, topic, args.timeout)
    if type_name is None:
        sys.stderr.write(f"timeout: no publisher of {topic} within {args.timeout} s\n")
        return 1
    cls = get_message(type_name)
    spin_until(node, lambda: node.count_publishers(topic) > 0, args.spin_time)
    node.create_subscription(cls, topic, lambda m: on_raw(node, m), adapted_qos(node, topic, "sensor_data"),
                             raw=raw)
    t_end = None if args.duration is None else time.monotonic() + args.duration
    next_report = time.monotonic() + 1.0
    try:
        while t_end is None or time.monotonic() < t_end:
            sleep_spin(node, next_report)
            next_report += 1.0
            report()
    except KeyboardInterrupt:
        pass
    return 0


def cmd_bw(args: argparse.Namespace) -> int:
    """Received bandwidth over a window of messages (serialised sizes), printed once a second."""
    topic = resolve_topic(args.topic)
    times: list[float] = []
    sizes: list[int] = []

    def on_raw(_node: Any, data: bytes) -> None:
        times.append(time.monotonic())
        sizes.append(len(data))
        del times[:-args.window], sizes[:-args.window]

    def report() -> None:
        if len(times) < 2:
            return
        span = time.monotonic() - times[0]
        rate = sum(sizes) / span
        unit = "B" if rate < 1000 else "KB" if rate < 1e6 else "MB"
        mean = sum(sizes) / len(sizes)
        print(f"{_bytes_text(rate, unit)}/s from {len(sizes)} messages\n\tMessage size mean: "
              f"{_bytes_text(mean, unit)} min: {_bytes_text(min(sizes), unit)} max: {_bytes_text(max(sizes), unit)}",
              flush=True)

    with cli_node("bw") as node:
        print(f"Subscribed to [{topic}]", flush=True)
        return _windowed(args, on_raw, report, node, topic, raw=True)


def cmd_delay(args: argparse.Namespace) -> int:
    """Age of each message's header.stamp on arrival (this node's clock), printed once a second."""
    topic = resolve_topic(args.topic)
    delays: list[float] = []
    fresh = [False]

    def on_msg(node: Any, msg: Any) -> None:
        if not hasattr(msg, "header"):
            raise ToolError("msg does not have header")
        now = node.get_clock().now().nanoseconds
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        delays.append((now - stamp) * 1e-9)
        del delays[:-args.window]
        fresh[0] = True

    def report() -> None:
        if not fresh[0]:
            print("no new messages", flush=True)
            return
        fresh[0] = False
        mean = sum(delays) / len(delays)
        std = math.sqrt(sum((d - mean) ** 2 for d in delays) / len(delays))
        print(f"average delay: {mean:.3f}\n\tmin: {min(delays):.3f}s max: {max(delays):.3f}s "
              f"std dev: {std:.5f}s window: {len(delays)}", flush=True)

    with cli_node("delay") as node:
        return _windowed(args, on_msg, report, node, topic, raw=False)


def cmd_pub(args: argparse.Namespace) -> int:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    topic = resolve_topic(args.topic)
    cls = get_message(args.type)
    try:
        values = yaml.safe_load(args.values) if args.values else {}
    except yaml.YAMLError as exc:
        raise ToolError(f"the passed value is not valid YAML: {exc}") from exc
    msg = cls()
    set_message_fields(msg, values)
    times = 1 if args.once else args.times
    wait_n = args.wait_matching_subscriptions
    if wait_n is None:
        wait_n = 1 if times is not None else 0
    qos = QoSProfile(depth=args.qos_depth,
                     reliability=ReliabilityPolicy.BEST_EFFORT if args.qos_reliability == "best_effort"
                     else ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL if args.qos_durability == "transient_local"
                     else DurabilityPolicy.VOLATILE)
    with cli_node("pub") as node:
        pub = node.create_publisher(cls, topic, qos)
        if wait_n > 0:
            if not spin_until(node, lambda: pub.get_subscription_count() >= wait_n, args.timeout):
                sys.stderr.write(f"timeout: fewer than {wait_n} subscriptions of {topic} within {args.timeout} s\n")
                return 1
        print("publisher: beginning loop")
        period = 1.0 / args.rate if args.rate > 0 else math.inf
        count = 0
        next_t = time.monotonic()
        try:
            while times is None or count < times:
                count += 1
                print(f"publishing #{count}: {msg!r}\n", flush=True)
                pub.publish(msg)
                if times is not None and count >= times:
                    break
                next_t += period
                sleep_spin(node, next_t, step_s=min(0.05, period))
            # keep the publisher alive a moment so that the last message is delivered
            spin_until(node, lambda: False, args.keep_alive)
        except KeyboardInterrupt:
            pass
    return 0


def cmd_hz(args: argparse.Namespace) -> int:
    topic = resolve_topic(args.topic)
    with cli_node("hz") as node:
        type_name = wait_for_type(node, topic, args.timeout)
        if type_name is None:
            sys.stderr.write(f"timeout: no publisher of {topic} within {args.timeout} s\n")
            return 1
        cls = get_message(type_name)
        stamps: list[float] = []

        def on_msg(_msg: Any) -> None:
            stamps.append(time.monotonic())
            del stamps[:-(args.window + 1)]

        spin_until(node, lambda: node.count_publishers(topic) > 0, args.spin_time)
        node.create_subscription(cls, topic, on_msg, qos_for_publishers(node, topic))
        t_end = None if args.duration is None else time.monotonic() + args.duration
        next_report = time.monotonic() + 1.0
        reported_at = -1.0
        try:
            while t_end is None or time.monotonic() < t_end:
                sleep_spin(node, next_report)
                next_report += 1.0
                if len(stamps) < 2 or stamps[-1] == reported_at:
                    if not stamps:
                        print("no new messages")
                    continue
                reported_at = stamps[-1]
                d = [b - a for a, b in itertools.pairwise(stamps)]
                mean = sum(d) / len(d)
                std = math.sqrt(sum((x - mean) ** 2 for x in d) / len(d))
                print(f"average rate: {1.0 / mean:.3f}\n\tmin: {min(d):.3f}s max: {max(d):.3f}s "
                      f"std dev: {std:.5f}s window: {len(d) + 1}", flush=True)
        except KeyboardInterrupt:
            pass
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rc2 topic", description="Various topic related sub-commands (as ros2 topic).")
    sub = ap.add_subparsers(dest="verb", metavar="VERB")

    def spin(p: argparse.ArgumentParser) -> None:
        p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S,
                       help="seconds to wait for discovery (default %(default)s)")

    p = sub.add_parser("list", help="Output a list of available topics")
    p.add_argument("-t", "--show-types", action="store_true", help="Additionally show the topic type")
    p.add_argument("-c", "--count-topics", action="store_true", help="Only display the number of topics discovered")
    p.add_argument("--include-hidden-topics", action="store_true", help="Consider hidden topics as well")
    spin(p)
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("info", help="Print information about a topic")
    p.add_argument("topic")
    p.add_argument("-v", "--verbose", action="store_true", help="Print node, endpoint type and QoS of each endpoint")
    spin(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("echo", help="Output messages from a topic")
    p.add_argument("topic")
    p.add_argument("type", nargs="?", default=None, help="message type (default: discovered)")
    add_qos_arguments(p, "sensor_data")
    p.add_argument("--csv", action="store_true", help="Output all recursive fields separated by commas")
    p.add_argument("--field", default=None, help="Echo a selected field of a message (e.g. pose.position)")
    p.add_argument("-f", "--full-length", action="store_true", help="Output all elements of arrays and strings")
    p.add_argument("-l", "--truncate-length", type=int, default=128,
                   help="The length to truncate arrays, bytes, and strings to (default: %(default)s)")
    p.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    p.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    p.add_argument("--flow-style", action="store_true", help="Print collections in the flow style")
    p.add_argument("--filter", dest="filter_expr", default=None,
                   help="Python expression of m (the message) to filter the messages printed")
    p.add_argument("--once", action="store_true", help="Print the first message received and then exit")
    p.add_argument("-n", "--times", type=int, default=None, metavar="N", help="Print N messages and then exit")
    p.add_argument("--timeout", type=float, default=None, help="give up after S seconds without a message")
    spin(p)
    p.set_defaults(func=cmd_echo)

    p = sub.add_parser("type", help="Print a topic's type")
    p.add_argument("topic")
    spin(p)
    p.set_defaults(func=cmd_type)

    p = sub.add_parser("find", help="Output a list of available topics of a given type")
    p.add_argument("topic_type")
    p.add_argument("-c", "--count-topics", action="store_true", help="Only display the number of topics discovered")
    p.add_argument("--include-hidden-topics", action="store_true", help="Consider hidden topics as well")
    spin(p)
    p.set_defaults(func=cmd_find)

    for verb, func, text in (("bw", cmd_bw, "Display bandwidth used by topic"),
                             ("delay", cmd_delay, "Display delay of topic from timestamp in header")):
        p = sub.add_parser(verb, help=text)
        p.add_argument("topic")
        p.add_argument("-w", "--window", type=int, default=100 if verb == "bw" else 10000,
                       help="window size, in # of messages (default %(default)s)")
        p.add_argument("--duration", type=float, default=None, help="exit after S seconds")
        p.add_argument("--timeout", type=float, default=None, help="give up after S seconds without a publisher")
        spin(p)
        p.set_defaults(func=func)

    p = sub.add_parser("pub", help="Publish a message to a topic")
    p.add_argument("topic")
    p.add_argument("type", help="message type, e.g. sensor_msgs/msg/JointState")
    p.add_argument("values", nargs="?", default="{}", help="values of the message fields in YAML")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="Publishing rate in Hz (default: 1)")
    p.add_argument("-1", "--once", action="store_true", help="Publish one message and exit")
    p.add_argument("-t", "--times", type=int, default=None, help="Publish this number of times and then exit")
    p.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                   help="Wait for N matching subscriptions (default 1 with --once/--times, else 0)")
    p.add_argument("--keep-alive", type=float, default=0.1, help="Keep publishing node alive for S s after the last")
    p.add_argument("--qos-reliability", choices=("reliable", "best_effort"), default="reliable")
    p.add_argument("--qos-durability", choices=("volatile", "transient_local"), default="volatile")
    p.add_argument("--qos-depth", type=int, default=10)
    p.add_argument("--timeout", type=float, default=None, help="give up waiting for subscriptions after S seconds")
    p.set_defaults(func=cmd_pub)

    p = sub.add_parser("hz", help="Print the average publishing rate to screen")
    p.add_argument("topic")
    p.add_argument("-w", "--window", type=int, default=10000, help="window size, in # of messages")
    p.add_argument("--duration", type=float, default=None, help="exit after S seconds")
    p.add_argument("--timeout", type=float, default=None, help="give up after S seconds without a publisher")
    spin(p)
    p.set_defaults(func=cmd_hz)
    return ap


def run_verbs(ap: argparse.ArgumentParser, argv: list[str] | None) -> int:
    args = ap.parse_args(argv)
    if getattr(args, "func", None) is None:
        ap.print_help()
        return 2
    try:
        return int(args.func(args))
    except ToolError as exc:
        sys.stderr.write(f"{ap.prog}: error: {exc}\n")
        return 1
    except KeyboardInterrupt:  # Ctrl-C ends a verb that runs until stopped: not an error
        return 0


def main(argv: list[str] | None = None) -> int:
    return run_verbs(build_parser(), argv)
