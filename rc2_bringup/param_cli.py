"""``rc2 param list | get | dump``: the ``ros2 param`` verbs over the nodes' parameter services.

    rc2 param list [/sim] [--param-type]
    rc2 param get /sim rate_hz            ->  Double value is: 1000.0
    rc2 param dump /sim                   ->  /sim: ros__parameters: ... (YAML, dotted names nested)
    rc2 param set /controller gains.kp "[200.0, 200.0]"   ->  Set parameter successful
    rc2 param describe /sim rate_hz       ->  Parameter name: rate_hz / Type: double / Constraints: ...
    rc2 param load /controller params.yaml [--no-use-wildcard]
    rc2 param delete /controller some.name
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import yaml

from rc2_bringup.graph_cli import node_names
from rc2_bringup.topic_cli import DEFAULT_SPIN_TIME_S, _hidden, cli_node, run_verbs, settle_graph, spin_until

SERVICE_TIMEOUT_S = 5.0
TYPE_NAMES = {1: "boolean", 2: "integer", 3: "double", 4: "string", 5: "byte array", 6: "boolean array",
              7: "integer array", 8: "double array", 9: "string array"}


def _fq(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _call(node: Any, srv_type: Any, service: str, request: Any) -> Any:
    client = node.create_client(srv_type, service)
    try:
        if not spin_until(node, client.service_is_ready, SERVICE_TIMEOUT_S):
            raise TimeoutError(f"service {service} not available")
        future = client.call_async(request)
        if not spin_until(node, future.done, SERVICE_TIMEOUT_S):
            raise TimeoutError(f"service {service} did not answer")
        return future.result()
    finally:
        node.destroy_client(client)


def list_names(node: Any, target: str) -> list[str]:
    from rcl_interfaces.srv import ListParameters

    resp = _call(node, ListParameters, f"{target}/list_parameters", ListParameters.Request())
    return sorted(resp.result.names)


def get_values(node: Any, target: str, names: list[str]) -> list[Any]:
    from rcl_interfaces.msg import ParameterValue
    from rcl_interfaces.srv import GetParameters

    resp = _call(node, GetParameters, f"{target}/get_parameters", GetParameters.Request(names=names))
    if len(resp.values) == len(names) or len(names) == 1:
        return list(resp.values) if resp.values else [ParameterValue()]
    # rclpy answers nothing at all when one name has no value (a typed empty list): ask one by one
    return [get_values(node, target, [n])[0] for n in names]


def describe(node: Any, target: str, names: list[str]) -> list[Any]:
    from rcl_interfaces.srv import DescribeParameters

    resp = _call(node, DescribeParameters, f"{target}/describe_parameters", DescribeParameters.Request(names=names))
    return list(resp.descriptors)


def python_value(v: Any) -> Any:
    """rcl_interfaces/ParameterValue -> plain Python (lists for arrays)."""
    return {
        1: lambda: v.bool_value, 2: lambda: v.integer_value, 3: lambda: v.double_value, 4: lambda: v.string_value,
        5: lambda: list(v.byte_array_value), 6: lambda: list(v.bool_array_value),
        7: lambda: list(v.integer_array_value), 8: lambda: list(v.double_array_value),
        9: lambda: list(v.string_array_value),
    }.get(v.type, lambda: None)()


def get_label_and_value(v: Any) -> tuple[str, Any]:
    """What ``ros2 param get`` prints: ('Double value is:', 1000.0)."""
    labels = {1: ("Boolean value is:", v.bool_value), 2: ("Integer value is:", v.integer_value),
              3: ("Double value is:", v.double_value), 4: ("String value is:", v.string_value),
              5: ("Byte values are:", v.byte_array_value), 6: ("Boolean values are:", v.bool_array_value),
              7: ("Integer values are:", v.integer_array_value), 8: ("Double values are:", v.double_array_value),
              9: ("String values are:", v.string_array_value)}
    return labels.get(v.type, ("Parameter not set.", None))


def _nodes(node: Any, target: str | None, spin_time: float) -> list[str]:
    if target is not None:
        names = settle_graph(node, lambda: node_names(node), spin_time, until=lambda ns: _fq(target) in ns)
    else:
        names = settle_graph(node, lambda: node_names(node), spin_time)
    if target is not None:
        if _fq(target) not in names:
            raise LookupError(f"Node not found: {_fq(target)}")
        return [_fq(target)]
    return [n for n in names if not _hidden(n)]


def cmd_list(args: argparse.Namespace) -> int:
    with cli_node("param") as node:
        try:
            targets = _nodes(node, args.node, args.spin_time)
        except LookupError as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
        for t in targets:
            try:
                names = list_names(node, t)
            except TimeoutError as exc:
                sys.stderr.write(f"{exc}\n")
                continue
            if args.node is None:
                print(f"{t}:")
            types = describe(node, t, names) if args.param_type else None
            for i, n in enumerate(names):
                suffix = f" (type: {TYPE_NAMES.get(types[i].type, 'not set')})" if types else ""
                print(f"  {n}{suffix}")
    return 0


def cmd_get(args: argparse.Namespace) -> int:
    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            (value,) = get_values(node, target, [args.name])
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    if value.type == 0:
        print("Parameter not set.")
        return 1
    label, v = get_label_and_value(value)
    print(v if args.hide_type else f"{label} {v}")
    return 0


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """Dotted parameter names as nested mappings, as ``ros2 param dump`` writes them."""
    out: dict[str, Any] = {}
    for name in sorted(flat):
        d = out
        parts = name.split(".")
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = flat[name]
    return out


def cmd_dump(args: argparse.Namespace) -> int:
    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            names = list_names(node, target)
            values = get_values(node, target, names)
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    flat = {n: python_value(v) for n, v in zip(names, values) if v.type != 0}
    sys.stdout.write(yaml.safe_dump({target: {"ros__parameters": nest(flat)}}, default_flow_style=False))
    return 0


def _set(node: Any, target: str, params: list[Any]) -> list[Any]:
    from rcl_interfaces.srv import SetParameters

    resp = _call(node, SetParameters, f"{target}/set_parameters", SetParameters.Request(parameters=params))
    return list(resp.results)


def _report(ok_text: str, fail_text: str, result: Any) -> bool:
    msg = ok_text if result.successful else fail_text
    if result.reason:
        msg += ": " + result.reason
    print(msg, file=sys.stdout if result.successful else sys.stderr)
    return bool(result.successful)


def cmd_set(args: argparse.Namespace) -> int:
    """The value is YAML, typed as ros2 param set types it (``1`` integer, ``1.0`` double, ``[1.0]`` ...)."""
    from rcl_interfaces.msg import Parameter
    from rclpy.parameter import get_parameter_value

    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            (result,) = _set(node, target, [Parameter(name=args.name, value=get_parameter_value(args.value))])
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    return 0 if _report("Set parameter successful", "Setting parameter failed", result) else 1


def cmd_delete(args: argparse.Namespace) -> int:
    from rcl_interfaces.msg import Parameter, ParameterValue

    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            (result,) = _set(node, target, [Parameter(name=args.name, value=ParameterValue(type=0))])
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    return 0 if _report("Deleted parameter successfully", "Deleting parameter failed", result) else 1


def cmd_load(args: argparse.Namespace) -> int:
    """Parameters of ``target`` (and of ``/**`` unless ``--no-use-wildcard``) from a dump-style YAML file."""
    from rclpy.parameter import parameter_dict_from_yaml_file

    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            try:
                params = list(parameter_dict_from_yaml_file(args.parameter_file, not args.no_use_wildcard,
                                                            target_nodes=[target]).values())
            except RuntimeError as exc:
                sys.stderr.write(f"{exc}\n")
                return 1
            results = _set(node, target, params)
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    ok = True
    for p, r in zip(params, results):
        ok &= _report(f"Set parameter {p.name} successful", f"Set parameter {p.name} failed", r)
    return 0 if ok else 1


def describe_text(d: Any) -> str:
    """One descriptor as ``ros2 param describe`` prints it."""
    lines = [f"Parameter name: {d.name}", f"  Type: {TYPE_NAMES.get(d.type, 'not set')}"]
    if d.description:
        lines.append(f"  Description: {d.description}")
    lines.append("  Constraints:")
    if d.read_only:
        lines.append("    Read only: true")
    ranges = list(d.floating_point_range) + list(d.integer_range)
    if ranges:
        lines += [f"    Min value: {ranges[0].from_value}", f"    Max value: {ranges[0].to_value}"]
        if ranges[0].step:
            lines.append(f"    Step: {ranges[0].step}")
    if d.additional_constraints:
        lines.append(f"    Additional constraints: {d.additional_constraints}")
    return "\n".join(lines)


def cmd_describe(args: argparse.Namespace) -> int:
    with cli_node("param") as node:
        try:
            target = _nodes(node, args.node, args.spin_time)[0]
            descriptors = describe(node, target, args.names)
        except (LookupError, TimeoutError) as exc:
            sys.stderr.write(f"{exc}\n")
            return 1
    for d in descriptors:
        print(describe_text(d))
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rc2 param", description="Various param related sub-commands (as ros2 param).")
    sub = ap.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="Output a list of available parameters")
    p.add_argument("node", nargs="?", default=None)
    p.add_argument("--param-type", action="store_true", help="Print parameter types with parameter names")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("get", help="Get parameter")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("--hide-type", action="store_true", help="Hide the type information")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_get)
    p = sub.add_parser("dump", help="Show all of the parameters of a node in a YAML file format")
    p.add_argument("node")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_dump)
    p = sub.add_parser("set", help="Set parameter")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("value", help="Value of the parameter (YAML: 1, 1.0, true, text, [1.0, 2.0])")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_set)
    p = sub.add_parser("delete", help="Delete parameter")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_delete)
    p = sub.add_parser("describe", help="Show descriptive information about declared parameters")
    p.add_argument("node")
    p.add_argument("names", nargs="+")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_describe)
    p = sub.add_parser("load", help="Load parameter file for a node")
    p.add_argument("node")
    p.add_argument("parameter_file")
    p.add_argument("--no-use-wildcard", action="store_true",
                   help="Do not load parameters in the '/**' namespace into the node")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_load)
    return ap


def main(argv: list[str] | None = None) -> int:
    return run_verbs(build_parser(), argv)
