"""``rc2 bench NAME``: benchmarks that print ratios measured side by side in one run.

Every module of :mod:`rc2_bringup.benchmarks` is one benchmark (``main(argv) -> int``); its
docstring's first line is the summary shown by ``rc2 bench --help``.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import sys
from pathlib import Path

from rc2_bringup import benchmarks


def available() -> dict[str, str]:
    """Benchmark name -> one-line summary, read from the modules' docstrings without importing them."""
    out: dict[str, str] = {}
    for info in sorted(pkgutil.iter_modules(benchmarks.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        path = Path(benchmarks.__path__[0]) / f"{info.name}.py"
        doc = ast.get_docstring(ast.parse(path.read_text())) if path.is_file() else None
        first = (doc or "").strip().splitlines()[0] if doc else ""
        out[info.name] = first.split(": ", 1)[-1] if first.startswith("``rc2 bench") else first
    return out


def main(argv: list[str]) -> int:
    benches = available()
    if not argv or argv[0] in ("-h", "--help"):
        sys.stdout.write("usage: rc2 bench NAME [ARGS...]\n\nbenchmarks:\n")
        for name, text in benches.items():
            sys.stdout.write(f"  {name:12s} {text}\n")
        sys.stdout.write("\nRun 'rc2 bench NAME --help' for a benchmark's options.\n")
        return 0 if argv else 2
    if argv[0] not in benches:
        sys.stderr.write(f"rc2 bench: unknown benchmark '{argv[0]}' (one of {', '.join(benches)})\n")
        return 2
    module = importlib.import_module(f"rc2_bringup.benchmarks.{argv[0]}")
    return int(module.main(argv[1:]) or 0)
