"""The pure layer must not import ROS, message packages or matplotlib (docs/architecture.md, Layers).

Checked statically on the source (every import statement, including function-local ones) and
dynamically: importing every pure module in a fresh interpreter must not load rclpy or matplotlib.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PURE_PACKAGES = ("rc2_core", "rc2_sim", "rc2_control", "rc2_planning", "rc2_vision")
# the shared node plumbing (parameters, QoS, run_node; the lockstep loop): node layer by definition
NODE_LAYER_FILES = ("rc2_core/rosutil.py", "rc2_core/directloop.py")
FORBIDDEN_TOP = ("rclpy", "matplotlib", "rosidl_runtime_py", "builtin_interfaces", "rosgraph_msgs")


def _pure_files() -> list[Path]:
    files = []
    for pkg in PURE_PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = f.relative_to(ROOT)
            if "nodes" not in rel.parts and rel.as_posix() not in NODE_LAYER_FILES:
                files.append(f)
    return files


def _is_forbidden(module: str) -> bool:
    top = module.split(".")[0]
    return top in FORBIDDEN_TOP or top.endswith("_msgs") or top.endswith("_srvs")


def _forbidden_imports(path: Path, root: Path = ROOT) -> list[str]:
    bad = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        bad += [f"{path.relative_to(root)}:{node.lineno} imports {n}" for n in names if _is_forbidden(n)]
    return bad


def test_checker_detects_a_forbidden_import(tmp_path: Path) -> None:
    """The static checker itself must flag an offending file (otherwise the next test proves nothing).

    The probe lives in a temporary directory, never in the source tree, where a parallel test worker
    importing the pure packages could pick it up.
    """
    probe = tmp_path / "_probe_forbidden.py"
    probe.write_text("def f():\n    import rclpy.node\n    from sensor_msgs.msg import Image\n    import numpy\n")
    assert len(_forbidden_imports(probe, root=tmp_path)) == 2


def test_pure_layer_has_no_ros_or_plotting_imports() -> None:
    files = _pure_files()
    assert len(files) >= 4, "expected the pure packages to contain modules"
    bad = [b for f in files for b in _forbidden_imports(f)]
    assert not bad, "pure modules must not import ROS or matplotlib:\n" + "\n".join(bad)


def test_importing_pure_modules_loads_no_ros() -> None:
    modules = [
        ".".join(f.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__") for f in _pure_files()
    ]
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module(m)\n"
        "bad = sorted(k for k in sys.modules if k.split('.')[0] in ('rclpy', 'matplotlib')"
        " or k.split('.')[0].endswith('_msgs'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"pure modules pulled in: {out.stdout.strip()}"
