"""docs/cli.md's coverage table tells the truth: every flag it marks "yes" or "rc2" is accepted by
the rc2 parser of that verb, and every flag it marks "no" is refused (so the table is updated when
one is added). Parsers only, no ROS."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from rc2_bringup import bag_cli, graph_cli, param_cli, topic_cli

DOC = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
PARSERS = {"topic": topic_cli.build_parser, "node": graph_cli.build_parser, "param": param_cli.build_parser,
           "bag": bag_cli.parser}


def rows() -> list[tuple[str, str, list[str], str]]:
    out = []
    for line in DOC.read_text().splitlines():
        m = re.match(r"^\| (topic|node|param|bag) \| ([a-z /]+) \| (.*?) \| (yes|no|rc2)\b", line)
        if m:
            flags = [f for f in re.findall(r"`(-[-\w*]+)`", m.group(3)) if "*" not in f]
            out.append((m.group(1), m.group(2).strip(), flags, m.group(4)))
    return out


def option_strings(command: str, verb: str) -> set[str]:
    ap = PARSERS[command]()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return {s for a in sub.choices[verb]._actions for s in a.option_strings}


def test_the_table_covers_every_verb_of_ros2() -> None:
    verbs = {(c, v) for c, v, _f, _s in rows()}
    for c, v in [("topic", x) for x in ("list", "info", "type", "find", "echo", "pub", "hz", "bw", "delay")] + [
            ("node", "list"), ("node", "info")] + [("param", x) for x in (
            "list", "get", "set", "delete", "describe", "dump", "load")] + [
            ("bag", x) for x in ("record", "info", "play", "reindex")]:
        assert (c, v) in verbs, (c, v)


@pytest.mark.parametrize(("command", "verb", "flags", "status"),
                         [r for r in rows() if r[2] and r[1] not in ("all verbs", "list / convert / burst")])
def test_flags_as_documented(command: str, verb: str, flags: list[str], status: str) -> None:
    have = option_strings(command, verb)
    for flag in flags:
        if status == "no":
            assert flag not in have, f"{command} {verb} {flag} exists: mark it yes in docs/cli.md"
        else:
            assert flag in have, f"{command} {verb} {flag} is documented but missing"
