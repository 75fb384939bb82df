"""rc2_bringup.plots_planning: the 003 ch. 12 figures are drawn (PNG files with the expected names)."""

from __future__ import annotations

from pathlib import Path

from rc2_bringup.plots_planning import main

PNG = b"\x89PNG\r\n\x1a\n"


def test_chapter12_figures(tmp_path: Path) -> None:
    assert main(["ch12", str(tmp_path)]) == 0
    for name in ("unicycle_rrt.png", "apf_local_minimum.png", "navigation_function.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, name  # a drawn figure, not an empty canvas
