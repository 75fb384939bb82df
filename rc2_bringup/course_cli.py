"""``rc2 course [QUERY]``: the course atlas: each course item with its code, test and scenario.

    rc2 course                      every entry of docs/course_atlas.yaml, in course order
    rc2 course "002 eq. (87)"       entries of that item (an equation inside a cited range matches too)
    rc2 course redundancy           entries whose item, title or code contains the word
    rc2 course --check              verify that every code path imports and every test exists

The atlas is a YAML file (``docs/course_atlas.yaml``) with one mapping per entry: ``item`` (seed file +
equation, section, problem or task), ``title``, ``code`` (dotted path), ``test``
(``tests/FILE.py::test_name``) and an optional ``scenario`` (``config/scenarios/NAME.yaml``).

References:
    the seed files 001 (assignment), 002 (course notes), 003 (solutions manual): /work/shared/seeds.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
ATLAS = ROOT / "docs" / "course_atlas.yaml"
PROG = "rc2 course"
FIELDS = ("item", "title", "code", "test", "scenario")


class AtlasError(ValueError):
    """The atlas file is missing, malformed, or an entry points to nothing."""


@dataclass(frozen=True)
class Entry:
    """One course item and where it lives in rc2."""

    item: str
    title: str
    code: str
    test: str
    scenario: str = ""

    @property
    def seed(self) -> str:
        return self.item[:3]


_ITEM = re.compile(r"^00[123] (eqs?\. \(\d+\)|§\d+(\.\d+)*|Problems? \d+\.\d+|Task \d+(\.\d+)*"
                   r"|\(S\d+\.\d+\)|section \d+)")


def load_atlas(path: Path = ATLAS) -> list[Entry]:
    """The atlas entries in course order (seed, then equations before sections, by number).

    Raises:
        AtlasError: unreadable file, unknown keys, missing fields, or an item not of the form "002 eq. (N)",
            "002 §N.M", "003 Problem N.M", "001 Task N.M".
    """
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise AtlasError(f"{path}: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("entries"), list):
        raise AtlasError(f"{path}: expected a mapping with a list 'entries'")
    out = []
    for i, raw in enumerate(data["entries"]):
        where = f"{path.name}: entry {i + 1}"
        if not isinstance(raw, dict):
            raise AtlasError(f"{where}: not a mapping")
        unknown = set(raw) - set(FIELDS)
        missing = [k for k in FIELDS[:4] if not raw.get(k)]
        if unknown or missing:
            raise AtlasError(f"{where}: unknown keys {sorted(unknown)} / missing {missing}")
        e = Entry(**{k: str(v) for k, v in raw.items()})
        if not _ITEM.match(e.item):
            raise AtlasError(f"{where}: item {e.item!r} is not like '002 eq. (87)', '002 §3.1', '003 Problem 3.22'")
        out.append(e)
    return sorted(out, key=_order)


def _numbers(item: str) -> list[float]:
    return [float(x) for x in re.findall(r"\d+(?:\.\d+)?", item[4:])]


def _order(e: Entry) -> tuple[str, int, float, str, str]:
    nums = _numbers(e.item) or [0.0]
    kind = 0 if " eq" in e.item else (1 if "§" in e.item or "section" in e.item else 2)
    return (e.seed, kind, nums[0], e.item, e.code)


def _equations(item: str) -> set[int]:
    """Equation numbers an item cites: "eqs. (84)-(91)" -> {84, ..., 91}, "eqs. (13), (22)-(25)" too."""
    if " eq" not in item:
        return set()
    out: set[int] = set()
    for a, b in re.findall(r"\((\d+)\)(?:\s*[-–]\s*\((\d+)\))?", item):
        lo = int(a)
        out.update(range(lo, (int(b) if b else lo) + 1))
    return out


def matches(entry: Entry, query: str) -> bool:
    """Does ``query`` select ``entry``? "002 eq. (N)" selects every 002 entry citing N (ranges included);
    "002 §3" selects §3 and its subsections; anything else is a case-insensitive substring of item, title
    or code."""
    q = query.strip()
    eq = re.match(r"^(00[123])\s+eqs?\.\s*\((\d+)\)$", q)
    if eq:
        return entry.seed == eq.group(1) and int(eq.group(2)) in _equations(entry.item)
    sec = re.match(r"^(00[123])\s+§\s*([\d.]+)$", q)
    if sec:
        m = re.search(r"§([\d.]+)", entry.item)
        return entry.seed == sec.group(1) and m is not None and (m.group(1) + ".").startswith(sec.group(2) + ".")
    low = q.lower()
    return any(low in s.lower() for s in (entry.item, entry.title, entry.code))


def resolve_code(dotted: str) -> object:
    """Import the longest module prefix of ``dotted`` and walk the rest as attributes.

    Raises:
        AtlasError: nothing importable, or a missing attribute.
    """
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                raise AtlasError(f"{dotted}: {'.'.join(parts[:k])} has no attribute path {'.'.join(parts[k:])}")
            obj = getattr(obj, attr)
        return obj
    raise AtlasError(f"{dotted}: no importable module")


def test_exists(ref: str, root: Path = ROOT) -> bool:
    """Is ``tests/FILE.py::test_name`` a test function defined at the top level of that file?"""
    path, _, name = ref.partition("::")
    f = root / path
    if not name or not f.is_file():
        return False
    tree = ast.parse(f.read_text(), filename=str(f))
    return any(isinstance(n, ast.FunctionDef) and n.name == name for n in tree.body)


def check(entries: list[Entry], root: Path = ROOT) -> list[str]:
    """Problems of the atlas (empty when every entry points to code, a test and its scenario, if any)."""
    problems = []
    for e in entries:
        try:
            resolve_code(e.code)
        except AtlasError as exc:
            problems.append(f"{e.item}: code {exc}")
        if not test_exists(e.test, root):
            problems.append(f"{e.item}: test {e.test} not found")
        if e.scenario and not (root / e.scenario).is_file():
            problems.append(f"{e.item}: scenario {e.scenario} not found")
    return problems


def format_table(entries: list[Entry]) -> str:
    lines = []
    for e in entries:
        lines.append(f"{e.item}  {e.title}")
        lines.append(f"    code: {e.code}")
        lines.append(f"    test: {e.test}")
        if e.scenario:
            lines.append(f"    run:  rc2 launch {e.scenario}")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description="the course atlas: course items -> code, test, scenario")
    parser.add_argument("query", nargs="?", default="", help='"002 eq. (87)", "003 Problem 3.22", "002 §3" or a word')
    parser.add_argument("--check", action="store_true", help="verify every entry's code, test and scenario exist")
    parser.add_argument("--atlas", type=Path, default=ATLAS, help="atlas file (default docs/course_atlas.yaml)")
    args = parser.parse_args(argv)
    try:
        entries = load_atlas(args.atlas)
    except AtlasError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if args.check:
        problems = check(entries)
        for p in problems:
            print(p, file=sys.stderr)
        print(f"{len(entries)} entries, {len(problems)} problems")
        return 1 if problems else 0
    chosen = [e for e in entries if matches(e, args.query)] if args.query else entries
    if not chosen:
        print(f"{PROG}: nothing matches {args.query!r}", file=sys.stderr)
        return 1
    print(format_table(chosen))
    if not args.query:
        seeds = sorted({e.seed for e in entries})
        print(f"\n{len(entries)} entries ({', '.join(f'{s}: {sum(e.seed == s for e in entries)}' for s in seeds)})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
