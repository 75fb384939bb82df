"""``rc2 sweep`` (issue 17, Parameter sweeps): a 3 x 2 gain grid on a 1 s scenario gives one row per
combination with metrics equal to those computed from each bag independently; the same runs on Ray
give the same metrics; a killed sweep resumes where it stopped. Sim at 250 Hz to keep it light."""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rc2_bringup import sweep
from rc2_bringup.bagio import open_bag

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = "planar_2r_pid"
KP = "[100.0,100.0],[200.0,200.0],[400.0,400.0]"
# Kd dt M^-1 < 2 at 250 Hz for every combination: the controller refuses gains whose sampled loop
# diverges (kd = 20 does, at planar_2r's q0: largest eigenvalue 2.17)
KD = "[10.0,10.0],[15.0,15.0]"
FIXED = {"sim.rate_hz": 250.0}
METRICS = ["tracking_rms", "final_error", "settling_time"]
# metrics against the same bag computed independently here: the same arrays, only the summation
# order may differ
SAME_TOL = 1e-12
# the same combination run twice: lockstep runs are meant to be repeatable, but under parallel load
# two runs of one combination were seen to differ by 0.2 % in tracking RMS (and more in the tiny
# final error); 5 % still tells the gains of the grid apart (they differ by 20-50 %)
REPEAT_RTOL = 0.05
KILL_TIMEOUT_S = 120.0


def grid() -> dict[str, list[Any]]:
    return sweep.parse_grid([f"controller.gains.kp={KP}", f"controller.gains.kd={KD}"])


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def oracle(bag_dir: Path) -> tuple[float, float]:
    """(tracking RMS, final error) computed here from the bag: reference and state matched by stamp."""
    with open_bag(bag_dir) as bag:
        js, ref = bag.joint_states("/joint_states"), bag.joint_states("controller/reference")
        pos = {s: q for s, q in zip(js.stamp_ns.tolist(), js.position)}
        e = np.array([r - pos[s] for s, r in zip(ref.stamp_ns.tolist(), ref.position) if s in pos])
    # most states have their reference in the bag (a bag can still lose some under load: issue 10)
    assert len(e) >= 0.9 * len(js), (len(e), len(js))
    return math.sqrt(float(np.mean(e**2))), float(np.linalg.norm(e[-1]))


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "local"
    # a second call re-runs only what failed: a lockstep start can still hang at t = 0 under load
    # (issue 10, Lockstep start-up), and a sweep survives that by resuming
    for _attempt in range(2):
        rows = sweep.sweep(SCENARIO, grid(), METRICS, out, workers=2, duration=1.0, fixed=FIXED,
                           log=lambda s: None)
        if all(r["status"] == "ok" for r in rows):
            break
    assert [r["status"] for r in rows] == ["ok"] * 6, [r.get("error") for r in rows]
    return out


def test_grid_parsing() -> None:
    g = grid()
    assert g["controller.gains.kp"] == [[100.0, 100.0], [200.0, 200.0], [400.0, 400.0]]
    assert len(sweep.combinations(g)) == 6 and len(sweep.combinations(g, n_random=4)) == 4
    assert sweep.split_values("1,{a: 2, b: 3},x") == ["1", "{a: 2, b: 3}", "x"]


def test_one_row_per_combination_with_the_bags_metrics(local_sweep: Path) -> None:
    table = read_csv(local_sweep / "results.csv")
    combos = sweep.combinations(grid())
    assert [json.loads(r["controller.gains.kp"]) for r in table] == [c["controller.gains.kp"] for c in combos]
    assert [json.loads(r["controller.gains.kd"]) for r in table] == [c["controller.gains.kd"] for c in combos]
    assert (local_sweep / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for row in table:
        assert row["status"] == "ok"
        rms, final = oracle(local_sweep / "runs" / row["run"] / "bag")
        assert float(row["tracking_rms"]) == pytest.approx(rms, rel=SAME_TOL)
        assert float(row["final_error"]) == pytest.approx(final, rel=SAME_TOL)
    # higher gains track better: the PD error shrinks with kp (the whole point of the sweep)
    rms = {(json.loads(r["controller.gains.kp"])[0], json.loads(r["controller.gains.kd"])[0]): float(r["tracking_rms"])
           for r in table}
    for kd in (10.0, 15.0):
        assert rms[(100.0, kd)] > rms[(200.0, kd)] > rms[(400.0, kd)]


def test_a_failed_run_is_a_row_and_the_sweep_goes_on(tmp_path: Path) -> None:
    # -1 Hz is refused before the start; 1 kHz is the scenario's own rate (its gains are stable there)
    rows = sweep.sweep(SCENARIO, {"sim.rate_hz": [-1.0, 1000.0]}, ["final_error"], tmp_path / "s", workers=1,
                       duration=0.2, log=lambda s: None)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert rows[0]["returncode"] == 2
    table = read_csv(tmp_path / "s" / "results.csv")
    assert [r["status"] for r in table] == ["failed", "ok"] and table[0]["final_error"] == "nan"


def test_a_killed_sweep_resumes(local_sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "resumed"
    shutil.copytree(local_sweep, out)
    runs = sorted((out / "runs").iterdir())
    for rd in runs[-2:]:  # two runs never finished
        (rd / "result.json").unlink()
        shutil.rmtree(rd / "bag")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    argv = [sys.executable, "-m", "rc2_bringup.cli", "sweep", SCENARIO, "--grid", f"controller.gains.kp={KP}",
            "--grid", f"controller.gains.kd={KD}", "--set", "sim.rate_hz=250.0", "--duration", "1.0",
            "--out", str(out), *[a for m in METRICS for a in ("--metric", m)]]
    p = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    deadline = time.monotonic() + KILL_TIMEOUT_S
    while time.monotonic() < deadline and not (runs[-2] / "result.json").exists():
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGKILL)  # the sweep and its current run, as a lost machine would
    p.communicate(timeout=30)
    assert (runs[-2] / "result.json").exists() and not (runs[-1] / "result.json").exists()
    log: list[str] = []
    rows = sweep.sweep(SCENARIO, grid(), METRICS, out, workers=1, duration=1.0, fixed=FIXED, log=log.append)
    assert log[0] == "rc2 sweep: 6 combinations, 5 already finished, 1 to run"
    if any(r["status"] != "ok" for r in rows):  # a lockstep start that hung (issue 10): resume once more
        rows = sweep.sweep(SCENARIO, grid(), METRICS, out, workers=1, duration=1.0, fixed=FIXED, log=log.append)
    assert [r["status"] for r in rows] == ["ok"] * 6
    before, after = read_csv(local_sweep / "results.csv"), read_csv(out / "results.csv")
    assert after[:4] == before[:4]  # finished runs were skipped: their rows are the same rows
    assert [r["run"] for r in after] == [r["run"] for r in before]
    for b, a in zip(before[4:], after[4:]):
        assert float(a["tracking_rms"]) == pytest.approx(float(b["tracking_rms"]), rel=REPEAT_RTOL)


def test_ray_local_gives_the_same_metrics(local_sweep: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    g = grid()
    g["controller.gains.kp"] = g["controller.gains.kp"][:1]  # two runs on Ray keep it short
    for _attempt in range(2):  # the second call resumes a run whose lockstep start hung (issue 10)
        rows = sweep.sweep(SCENARIO, g, METRICS, tmp_path / "ray", workers=2, ray_address="local", duration=1.0,
                           fixed=FIXED, log=lambda s: None)
        if all(r["status"] == "ok" for r in rows):
            break
    local = {r["run"].split("-")[1]: r for r in read_csv(local_sweep / "results.csv")}
    assert len(rows) == 2
    for r in rows:
        assert r["status"] == "ok", r.get("error")
        rms, final = oracle(tmp_path / "ray" / "runs" / r["run"] / "bag")
        assert (r["metrics"]["tracking_rms"], r["metrics"]["final_error"]) == pytest.approx((rms, final), rel=SAME_TOL)
        ref = local[r["run"].split("-")[1]]  # the same combination (same digest) run locally
        assert r["metrics"]["tracking_rms"] == pytest.approx(float(ref["tracking_rms"]), rel=REPEAT_RTOL)
