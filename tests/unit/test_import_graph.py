"""The package layering of docs/architecture.md (Layers), checked on the source.

``rc2_core`` sits under everything and imports no other rc2 package; the algorithm packages
(``rc2_sim``, ``rc2_control``, ``rc2_planning``, ``rc2_vision``) never import the orchestrator
``rc2_bringup``; and no two rc2 modules import each other, directly or through others (every import
statement counts, function-local ones included: a lazy import hides a cycle, it does not remove it).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("rc2_core", "rc2_sim", "rc2_control", "rc2_planning", "rc2_vision", "rc2_bringup")
ALGORITHM_PACKAGES = ("rc2_sim", "rc2_control", "rc2_planning", "rc2_vision")


def module_name(path: Path, root: Path) -> str:
    return ".".join(path.relative_to(root).with_suffix("").parts).removesuffix(".__init__")


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """Module -> the rc2 modules it imports (``from pkg import mod`` resolves to ``pkg.mod`` when that is a module)."""
    files = {module_name(f, root): f for pkg in packages for f in sorted((root / pkg).rglob("*.py"))}
    graph: dict[str, set[str]] = {}
    for mod, f in files.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(f.read_text(), filename=str(f))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in files else node.module
                           for a in node.names]
            for t in targets:
                while t and t not in files:
                    t = t.rpartition(".")[0]
                if t and t != mod and not mod.startswith(t + "."):  # a package's own __init__ is not a cycle
                    deps.add(t)
        graph[mod] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def package_edges(graph: dict[str, set[str]]) -> set[tuple[str, str]]:
    return {(a.split(".")[0], b.split(".")[0]) for a, deps in graph.items() for b in deps
            if a.split(".")[0] != b.split(".")[0]}


def test_checker_finds_a_lazy_cycle_and_an_upward_import(tmp_path: Path) -> None:
    """The checks below must be able to fail: a probe tree with a function-local cycle and an upward import."""
    for pkg in ("rc2_core", "rc2_sim", "rc2_bringup"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "rc2_sim" / "a.py").write_text("from rc2_sim.b import f\n")
    (tmp_path / "rc2_sim" / "b.py").write_text("def f():\n    from rc2_sim import a\n")
    (tmp_path / "rc2_core" / "c.py").write_text("import rc2_sim.a\n")
    (tmp_path / "rc2_sim" / "d.py").write_text("from rc2_bringup import x\n")
    g = import_graph(tmp_path, ("rc2_core", "rc2_sim", "rc2_bringup"))
    assert cycles(g) == [["rc2_sim.a", "rc2_sim.b"]]
    assert ("rc2_core", "rc2_sim") in package_edges(g)
    assert ("rc2_sim", "rc2_bringup") in package_edges(g)


def test_no_import_cycles_between_rc2_modules() -> None:
    g = import_graph(ROOT, PACKAGES)
    assert len(g) > 50, "expected the rc2 packages to hold modules"
    assert cycles(g) == []


def test_rc2_core_imports_no_other_rc2_package() -> None:
    up = sorted(b for a, b in package_edges(import_graph(ROOT, PACKAGES)) if a == "rc2_core")
    assert up == []


def test_algorithm_packages_do_not_import_the_orchestrator() -> None:
    edges = package_edges(import_graph(ROOT, PACKAGES))
    bad = sorted(e for e in edges if e[0] in ALGORITHM_PACKAGES and e[1] == "rc2_bringup")
    assert bad == []


def test_package_graph_is_layered() -> None:
    """The package-level graph itself has no cycle (rc2_sim and rc2_control do not lean on each other)."""
    edges = package_edges(import_graph(ROOT, PACKAGES))
    g: dict[str, set[str]] = {}
    for a, b in edges:
        g.setdefault(a, set()).add(b)
    assert cycles(g) == [], sorted(edges)
