"""``rc2 bench control`` (rc2_bringup.benchmarks.control): every torque law timed next to Pinocchio's RNEA."""

from __future__ import annotations

import json

from rc2_bringup.benchmarks.control import bench_robot, main
from rc2_control.laws import LAWS


def test_bench_times_every_law_against_rnea() -> None:
    """Every torque law of the registry is timed, and each ratio is its time over the RNEA time of the same run.

    Speed itself is measured by `rc2 bench control`, not asserted here (a shared machine is noisy).
    """
    res = bench_robot("planar_2r", steps=30, repeats=1)
    laws = res["laws"]
    assert isinstance(laws, dict)
    torque_laws = {name for name, cls in LAWS.items() if cls.command_mode == "torque"}
    assert set(laws) == torque_laws
    rnea_us = float(res["rnea_us"])  # type: ignore[arg-type]
    assert rnea_us > 0
    for name, row in laws.items():
        assert row["us"] > 0, name
        # the ratio (rounded to 0.1) is computed from unrounded times; us and rnea_us are rounded to
        # 0.01 us, so us / rnea_us may differ from it by 0.005 / rnea + us * 0.005 / rnea^2 more
        tol = 0.05 + 0.005 / rnea_us + row["us"] * 0.005 / rnea_us**2 + 1e-9
        assert abs(row["ratio"] - row["us"] / rnea_us) <= tol, name


def test_bench_command_prints_json_last(capsys) -> None:
    assert main(["--robots", "planar_2r", "--steps", "10", "--repeats", "1"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    data = json.loads(last)
    assert set(data) == {"planar_2r"} and "laws" in data["planar_2r"]


def test_bench_times_every_model_operation_raw_checked_and_unchecked() -> None:
    """Each RobotModel operation gets raw / checked / unchecked times and their ratios (speed not asserted)."""
    res = bench_robot("planar_2r", steps=20, repeats=1)
    ops = res["operations"]
    assert isinstance(ops, dict)
    assert set(ops) == {"inertia", "coriolis", "gravity", "nle", "inverse_dynamics", "forward_dynamics", "regressor",
                        "momentum", "fk", "jacobian", "jacobian_dot_qd"}
    for name, o in ops.items():
        assert o["raw_us"] > 0 and o["checked_us"] > 0 and o["unchecked_us"] > 0, name
        # ratios rounded to 1e-3 from unrounded times; times rounded to 1e-3 us
        tol = 1e-3 + 1e-3 / o["raw_us"] * (1 + o["unchecked_us"] / o["raw_us"]) + 1e-9
        assert abs(o["unchecked_ratio"] - o["unchecked_us"] / o["raw_us"]) <= tol, name
