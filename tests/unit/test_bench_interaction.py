"""``rc2 bench interaction`` (rc2_bringup.benchmarks.interaction): law costs against RNEA, hybrid settling."""

from __future__ import annotations

import json

from rc2_bringup.benchmarks.interaction import INTERACTION_LAWS, bench_laws, main
from rc2_control.laws import LAWS


def test_every_interaction_law_is_timed_against_rnea() -> None:
    """Speed itself is not asserted (a shared machine is noisy); the ratio is the law's time over RNEA's."""
    assert set(INTERACTION_LAWS) <= set(LAWS)
    res = bench_laws(steps=20, repeats=1)
    laws = res["laws"]
    assert isinstance(laws, dict) and set(laws) == set(INTERACTION_LAWS)
    rnea_us = float(res["rnea_us"])  # type: ignore[arg-type]
    for name, row in laws.items():
        # us and rnea_us are rounded to 0.01 us, the ratio to 0.1 (see tests/unit/test_laws_bench.py)
        tol = 0.05 + 0.005 / rnea_us + row["us"] * 0.005 / rnea_us**2 + 1e-9
        assert abs(row["ratio"] - row["us"] / rnea_us) <= tol, name


def test_bench_prints_json_with_the_hybrid_settling_time(capsys) -> None:
    """003 P9.10: ë + 16 ė + 100 e = 0 (ω_n = 10, ζ = 0.8) settles within 2 % in about 4 / (ζ ω_n) = 0.5 s;
    the run (2 s) must report a finite settling time below 1 s and the final force at -50 N (1 %)."""
    assert main(["--steps", "10", "--repeats", "1", "--duration", "2.0"]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    hyb = data["hybrid"]
    assert 0.0 < hyb["settling_2pct_s"] <= hyb["settling_1pct_s"] < 1.0
    assert abs(hyb["final_force_N"] + 50.0) < 0.5
    assert set(data["sim"]) == {"free_us", "contact_ft_us"}
