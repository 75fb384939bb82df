"""``rc2 bench ik`` (rc2_bringup.benchmarks.ik): the comparison runs and judges both solvers by rc2's FK."""

from __future__ import annotations

import json

import pytest

from rc2_bringup.benchmarks.ik import main, run


def test_bench_runs_on_a_few_poses_and_rc2_solves_them_all() -> None:
    res = run(5, seed=3, tol=1e-6)
    assert res["rc2"]["success_rate"] == 1.0 and res["rc2"]["within_limits"] == 1.0
    if isinstance(res["ik_LM"], dict):  # Robotics Toolbox installed: judged by the same oracle
        assert 0.0 <= res["ik_LM"]["success_rate"] <= 1.0
        assert res["ratio_median_rc2_over_ik_LM"] > 0


def test_bench_cli_prints_json_last(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--poses", "3"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(last)["poses"] == 3
