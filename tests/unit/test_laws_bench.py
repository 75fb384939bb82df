"""``rc2 bench control`` (rc2_control.bench): every torque law timed next to Pinocchio's RNEA."""

from __future__ import annotations

import json

from rc2_control.bench import bench_robot, main


def test_bench_times_every_law_against_rnea() -> None:
    res = bench_robot("planar_2r", steps=30, repeats=1)
    laws = res["laws"]
    assert isinstance(laws, dict)
    for name in ("pd", "computed_torque", "adaptive", "cartesian_fl", "robust"):
        assert laws[name]["us"] > 0
    assert float(res["rnea_us"]) > 0  # type: ignore[arg-type]
    # computed torque evaluates the inverse dynamics once: it cannot be cheaper than one raw RNEA
    assert laws["computed_torque"]["ratio"] >= 1.0
    # the adaptive law needs five regressor evaluations: dearer than computed torque
    assert laws["adaptive"]["us"] > laws["computed_torque"]["us"]


def test_bench_command_prints_json_last(capsys) -> None:
    assert main(["--robots", "planar_2r", "--steps", "10", "--repeats", "1"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    data = json.loads(last)
    assert set(data) == {"planar_2r"} and "laws" in data["planar_2r"]
