"""``rc2 node list | info``: the ``ros2 node`` verbs (direct discovery, no daemon).

    rc2 node list [-a] [-c]
    rc2 node info /sim
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rc2_bringup.topic_cli import DEFAULT_SPIN_TIME_S, _hidden, cli_node, run_verbs, settle_graph


def node_names(node: Any) -> list[str]:
    return sorted({(ns.rstrip("/") + "/" + n) for n, ns in node.get_node_names_and_namespaces()})


def cmd_list(args: argparse.Namespace) -> int:
    with cli_node("node") as node:
        names = settle_graph(node, lambda: node_names(node), args.spin_time)
    names = [n for n in names if args.all or not _hidden(n)]
    if args.count_nodes:
        print(len(names))
        return 0
    for n in names:
        print(n)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    target = args.node if args.node.startswith("/") else "/" + args.node
    ns, _, name = target.rpartition("/")
    ns = ns or "/"
    with cli_node("node") as node:
        names = settle_graph(node, lambda: node_names(node), args.spin_time, until=lambda ns: target in ns)
        if target not in names:
            sys.stderr.write(f"Unable to find node '{target}'\n")
            return 1
        settle_graph(node, lambda: (node.get_publisher_names_and_types_by_node(name, ns),
                                    node.get_subscriber_names_and_types_by_node(name, ns)), args.spin_time)
        print(target)
        sections = (
            ("Subscribers", node.get_subscriber_names_and_types_by_node(name, ns)),
            ("Publishers", node.get_publisher_names_and_types_by_node(name, ns)),
            ("Service Servers", node.get_service_names_and_types_by_node(name, ns)),
        )
        for title, items in sections:
            print(f"  {title}:")
            for topic, types in sorted(items):
                print(f"    {topic}: {', '.join(types)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rc2 node", description="Various node related sub-commands (as ros2 node).")
    sub = ap.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="Output a list of available nodes")
    p.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    p.add_argument("-c", "--count-nodes", action="store_true", help="Only display the number of nodes discovered")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("info", help="Output information about a node")
    p.add_argument("node")
    p.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S)
    p.set_defaults(func=cmd_info)
    return ap


def main(argv: list[str] | None = None) -> int:
    return run_verbs(build_parser(), argv)
