"""``rc2 launch`` lifecycle with stand-in nodes: clean runs, escalation, required nodes, respawn,
signals to the launcher and its children, invalid scenarios (issue 3, Orchestrator).

The stand-in (tests/integration/fake_nodes/fake_node.py) publishes ``/clock`` faster than real
time so that a run of a few sim seconds takes a fraction of a wall second.
"""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from rc2_bringup.procs import group_alive
from tests.integration.conftest import FAKE_NODE, LaunchHandle

pytestmark = pytest.mark.integration

# Waits for launcher output: process start-up is ~0.5 s of Python imports per node, several
# nodes start at once on 2 shared cores, so 30 s only triggers on a real hang.
LINE_TIMEOUT_S = 30.0
RUN_TIMEOUT_S = 60.0


# A stand-in stops within ~0.1 s of SIGINT when idle, but rclpy's shutdown can take over a second
# on 2 cores shared with other test workers: 5 s before SIGTERM unless a test wants escalation.
SIGINT_TIMEOUT_S = 5.0
ESCALATE_AFTER_S = 1.0  # tests whose node ignores the signal


def scenario(tmp_path: Path, nodes: str, duration: float = 2.0, extra: str = "",
             sigint_timeout_s: float = SIGINT_TIMEOUT_S) -> Path:
    path = tmp_path / "fake.yaml"
    path.write_text(
        f"robot: planar_2r\nduration: {duration}\nrecord: none\nsigint_timeout_s: {sigint_timeout_s}\n"
        f"sigterm_timeout_s: {ESCALATE_AFTER_S}\n{extra}nodes:\n{nodes}"
    )
    return path


CLOCK = f"""  - module: {FAKE_NODE}
    name: clock
    parameters: {{publish_clock: true, clock_speed: 5.0}}
"""


def fake(name: str, params: str = "", more: str = "") -> str:
    return f"  - module: {FAKE_NODE}\n    name: {name}\n    parameters: {{{params}}}\n{more}"


def test_clean_run_exit_zero_prefixed_output_and_lifecycle_lines(run_scenario, tmp_path):
    path = scenario(tmp_path, CLOCK + fake("worker", "grandchild: true"))
    res = run_scenario(path, record=False, overrides={"clock.clock_speed": 4.0}, timeout_s=RUN_TIMEOUT_S)
    out = res.stdout
    assert res.returncode == 0, out
    domain = int(re.search(r"ROS_DOMAIN_ID=(\d+)", out).group(1))
    assert 50 <= domain <= 100, out  # the orchestrator's pool
    assert set(res.pids) == {"clock", "worker"}, out
    # parameters reach the node through the generated file: robot from the scenario, --set value
    assert "[clock] fake node /clock up: robot=planar_2r clock_speed=4.0" in out, out
    assert "[worker] fake node /worker up: robot=planar_2r" in out, out
    assert re.search(r"^\[launch\] graph ready after [\d.]+ s: 2 nodes discovered", out, re.M), out
    # the stand-in's clock counts from its own start, so the first value seen may be late under load
    reached = re.search(r"^\[launch\] duration reached: sim time (\d+\.\d+) s", out, re.M)
    assert reached and float(reached.group(1)) >= 2.0, out
    assert "[launch] sending SIGINT to clock, worker" in out, out
    for name in ("clock", "worker"):
        assert re.search(rf"^\[launch\] process {name} \(pid \d+\) exited: exit code 0", out, re.M), out
    assert "[launch] clean run: exit status 0" in out
    # the worker's grandchild (a `sleep`) shares its process group and is gone too (fixture checks groups)


def test_node_ignoring_sigint_is_escalated_to_sigterm(run_scenario, tmp_path):
    path = scenario(tmp_path, CLOCK + fake("stubborn", "ignore_sigint: true"), sigint_timeout_s=ESCALATE_AFTER_S)
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    assert res.returncode == 1, res.stdout
    assert "[stubborn] got SIGINT (ignored)" in res.stdout
    # (the clock may be named too when a loaded machine delays its exit past the 1 s)
    assert re.search(r"^\[launch\] (clock, )?stubborn still running: escalating to SIGTERM", res.stdout, re.M)
    assert "escalating to SIGKILL" not in res.stdout
    assert re.search(r"(clock, )?stubborn did not stop on SIGINT", res.stdout)
    # before SIGTERM the launcher asks it where it is stuck: its Python stack, in its own log lines
    assert re.search(r"^\[launch\] (clock, )?stubborn did not stop on SIGINT: its Python stacks follow",
                     res.stdout, re.M)
    assert re.search(r"^\[stubborn\] .*File .*fake_node\.py", res.stdout, re.M), res.stdout


def test_node_ignoring_sigint_and_sigterm_is_killed(run_scenario, tmp_path):
    path = scenario(tmp_path, CLOCK + fake("mule", "ignore_sigint: true, ignore_sigterm: true"),
                    sigint_timeout_s=ESCALATE_AFTER_S)
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    assert res.returncode == 1, res.stdout
    assert re.search(r"^\[launch\] (clock, )?mule still running: escalating to SIGTERM", res.stdout, re.M)
    assert "[launch] mule still running: escalating to SIGKILL" in res.stdout
    assert re.search(r"process mule \(pid \d+\) exited: killed by SIGKILL", res.stdout), res.stdout


def test_required_node_exit_shuts_everything_down(run_scenario, tmp_path):
    slow_clock = CLOCK.replace("clock_speed: 5.0", "clock_speed: 0.01")  # duration never reached
    path = scenario(tmp_path, slow_clock + fake("vital", "crash_after_s: 0.5, crash_code: 7", "    required: true\n"),
                    duration=100.0)
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    assert res.returncode == 1, res.stdout
    assert re.search(r"process vital \(pid \d+\) exited: exit code 7", res.stdout), res.stdout
    assert "required node 'vital' exited: shutting everything down" in res.stdout
    assert "[launch] sending SIGINT to clock" in res.stdout
    assert "duration reached" not in res.stdout


def test_respawn_with_delay_and_retry_limit(run_scenario, tmp_path):
    respawn = "    respawn: true\n    respawn_delay: 0.2\n    respawn_max_retries: 2\n"
    path = scenario(tmp_path, fake("phoenix", "crash_after_s: 0.2", respawn), duration=100.0)
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    out = res.stdout
    assert len(res.pids["phoenix"]) == 3, out  # first start + 2 respawns
    assert "respawning phoenix in 0.2 s (retry 1/2)" in out
    assert "respawning phoenix in 0.2 s (retry 2/2)" in out
    assert "phoenix: respawn retries exhausted (2)" in out
    assert "every node exited before the duration was reached" in out
    assert res.returncode == 1, out  # crashes make the run unclean


def test_no_respawn_while_shutting_down(run_scenario, tmp_path):
    path = scenario(tmp_path, CLOCK + fake("lazarus", "stop_code: 1",
                                           "    respawn: true\n    respawn_delay: 0.0\n"))
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    assert len(res.pids["lazarus"]) == 1, res.stdout
    assert "respawning" not in res.stdout
    assert re.search(r"process lazarus \(pid \d+\) exited: exit code 1", res.stdout), res.stdout
    assert res.returncode == 1, res.stdout


def test_wall_timeout_without_clock(run_scenario, tmp_path):
    path = scenario(tmp_path, fake("idle"), extra="wall_timeout_s: 1.5\n")
    res = run_scenario(path, record=False, timeout_s=RUN_TIMEOUT_S)
    assert res.returncode == 1, res.stdout
    assert "error: wall timeout after 1.5 s, no /clock received of 2 s" in res.stdout


def _long_run(launch, tmp_path) -> LaunchHandle:
    slow = CLOCK.replace("clock_speed: 5.0", "clock_speed: 0.01")
    h = launch(str(scenario(tmp_path, slow + fake("worker", "grandchild: true"), duration=100.0)), "--no-record")
    h.wait_for(r"^\[launch\] graph ready", LINE_TIMEOUT_S)
    for name in ("clock", "worker"):
        h.wait_for(rf"^\[{name}\] fake node /{name} up", LINE_TIMEOUT_S)
    return h


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_to_launcher_stops_every_child(launch, tmp_path, sig, status):
    h = _long_run(launch, tmp_path)
    h.signal(sig)
    assert h.wait(RUN_TIMEOUT_S) == status, h.stdout
    assert f"[launch] received {signal.Signals(sig).name}: shutting down" in h.stdout
    for name in ("clock", "worker"):
        assert re.search(rf"process {name} \(pid \d+\) exited: exit code 0", h.stdout), h.stdout
    assert not h.alive_children(), h.stdout


def test_sigkill_of_launcher_takes_children_down(launch, tmp_path):
    h = _long_run(launch, tmp_path)
    pids = [p for ps in h.pids().values() for p in ps]
    h.proc.kill()
    h.wait(RUN_TIMEOUT_S)
    # PR_SET_PDEATHSIG delivers SIGKILL to every node as soon as the launcher dies
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and any(_pid_alive(p) for p in pids):
        time.sleep(0.05)
    assert not any(_pid_alive(p) for p in pids), (pids, h.stdout)
    for p in pids:  # a node's own children are out of PDEATHSIG's reach: clean them up here
        if group_alive(p):
            os.killpg(p, signal.SIGKILL)


def test_sigkill_of_a_child_is_reported_and_run_is_unclean(launch, tmp_path):
    mid = CLOCK.replace("clock_speed: 5.0", "clock_speed: 1.0")
    h = launch(str(scenario(tmp_path, mid + fake("victim"), duration=4.0)), "--no-record")
    h.wait_for(r"^\[launch\] graph ready", LINE_TIMEOUT_S)
    os.kill(h.pids()["victim"][0], signal.SIGKILL)
    assert h.wait(RUN_TIMEOUT_S) == 1, h.stdout
    assert re.search(r"process victim \(pid \d+\) exited: killed by SIGKILL", h.stdout), h.stdout
    assert "duration reached" in h.stdout  # a non-required node's death does not end the run
    assert "node 'victim' exited with killed by SIGKILL" in h.stdout
    # a run longer than 2 wall seconds prints sim-time progress
    assert re.search(r"^\[launch\] sim time (no /clock yet|[\d.]+ / 4 s) \(wall [\d.]+ s\)$", h.stdout, re.M), h.stdout


def test_parallel_runs_get_distinct_domain_ids(launch, tmp_path):
    a = tmp_path / "a"
    b = tmp_path / "b"
    a.mkdir()
    b.mkdir()
    slow = CLOCK.replace("clock_speed: 5.0", "clock_speed: 0.01")
    h1 = launch(str(scenario(a, slow, duration=100.0)), "--no-record")
    h2 = launch(str(scenario(b, slow, duration=100.0)), "--no-record")
    d1 = h1.wait_for(r"ROS_DOMAIN_ID=(\d+)", LINE_TIMEOUT_S).group(1)
    d2 = h2.wait_for(r"ROS_DOMAIN_ID=(\d+)", LINE_TIMEOUT_S).group(1)
    assert d1 != d2
    for h in (h1, h2):
        h.wait_for(r"^\[launch\] started clock", LINE_TIMEOUT_S)
        h.signal(signal.SIGINT)
    for h in (h1, h2):
        assert h.wait(RUN_TIMEOUT_S) == 130, h.stdout


def _pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


INVALID = [
    ("unknown key", "robot: planar_2r\nduration: 1.0\ncolour: red\nnodes:\n" + CLOCK, "key 'colour': unknown key"),
    ("missing robot", "duration: 1.0\nnodes:\n" + CLOCK, "key 'robot': missing"),
    ("unknown robot", "robot: r2d2\nduration: 1.0\nnodes:\n" + CLOCK, "key 'robot': unknown robot 'r2d2'"),
    ("bad type", "robot: planar_2r\nduration: five\nnodes:\n" + CLOCK, "key 'duration': expected a finite number"),
    ("unknown module", "robot: planar_2r\nduration: 1.0\nnodes:\n  - module: teleporter\n",
     "key 'nodes[0].module': unknown node module 'teleporter'"),
    ("missing dotted module", "robot: planar_2r\nduration: 1.0\nnodes:\n  - module: tests.no_such_node\n",
     "key 'nodes[0].module': unknown node module 'tests.no_such_node': python module tests.no_such_node not found"),
    ("node unknown key", "robot: planar_2r\nduration: 1.0\nnodes:\n" + CLOCK + "    colour: red\n",
     "key 'nodes[0].colour': unknown key"),
    ("nested list param", "robot: planar_2r\nduration: 1.0\nnodes:\n" + fake("n", "x: [[1, 2]]"),
     "key 'nodes[0].parameters.x': lists must be flat"),
]


@pytest.mark.parametrize(("what", "text", "message"), INVALID, ids=[i[0] for i in INVALID])
def test_invalid_scenario_fails_before_any_process(launch, tmp_path, what, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    h = launch(str(path), "--no-record")
    assert h.wait(RUN_TIMEOUT_S) == 2, h.stdout
    assert f"rc2 launch: error: {path}: {message}" in h.stdout, h.stdout
    assert "started" not in h.stdout, h.stdout


def test_existing_record_dir_fails_before_any_process(launch, tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "old.mcap").write_bytes(b"x")
    path = tmp_path / "rec.yaml"
    path.write_text("robot: planar_2r\nduration: 1.0\nrecord: all\nnodes:\n" + CLOCK)
    h = launch(str(path), "--record", str(bag))
    assert h.wait(RUN_TIMEOUT_S) == 2, h.stdout
    assert f"rc2 launch: error: --record {bag}: already exists; choose a new directory" in h.stdout
    assert "started" not in h.stdout and (bag / "old.mcap").read_bytes() == b"x"


@pytest.mark.parametrize(("item", "message"), [
    ("clock.clock_speed", "expected NODE.PARAM=VALUE"),
    ("clockspeed=1.0", "expected NODE.PARAM=VALUE"),
    ("ghost.x=1", "no node named 'ghost'"),
    ("clock.x={a: 1}", "value must be a number, string, boolean or flat list"),
])
def test_bad_set_fails_before_any_process(launch, tmp_path, item, message):
    h = launch(str(scenario(tmp_path, CLOCK)), "--no-record", "--set", item)
    assert h.wait(RUN_TIMEOUT_S) == 2, h.stdout
    assert message in h.stdout and "started" not in h.stdout, h.stdout


# --- with the real nodes: the bag survives Ctrl-C and a killed required node -----------------------

REAL_SCENARIO = "planar_2r_gravity_compensation"


def _real_run(launch, tmp_path) -> tuple[LaunchHandle, Path]:
    bag = tmp_path / "bag"
    h = launch(REAL_SCENARIO, "--record", str(bag), "--duration", "1000", "--set", "sim.rate_hz=250.0")
    h.wait_for(r"^\[launch\] graph ready", 2 * LINE_TIMEOUT_S)
    return h, bag


def _bag_states(bag: Path):
    from rc2_bringup import bagio

    with bagio.open_bag(bag) as b:
        return b.joint_states()


def test_ctrl_c_on_a_real_run_closes_the_bag(launch, tmp_path):
    h, bag = _real_run(launch, tmp_path)
    h.signal(signal.SIGINT)
    assert h.wait(RUN_TIMEOUT_S) == 130, h.stdout
    for name in ("sim", "controller", "recorder"):
        assert re.search(rf"process {name} \(pid \d+\) exited: exit code 0", h.stdout), h.stdout
    # the recorder is stopped last: the bag is closed (metadata written) and holds the run from step 0
    js = _bag_states(bag)
    assert len(js.t) > 0 and js.t[0] == 0.0
    np.testing.assert_allclose(np.diff(js.t), 1.0 / 250.0, atol=1e-9)


def test_killed_required_sim_ends_the_run_and_keeps_the_bag(launch, tmp_path):
    h, bag = _real_run(launch, tmp_path)
    os.kill(h.pids()["sim"][0], signal.SIGKILL)
    assert h.wait(RUN_TIMEOUT_S) == 1, h.stdout
    assert "required node 'sim' exited (killed by SIGKILL)" in h.stdout
    assert re.search(r"process recorder \(pid \d+\) exited: exit code 0", h.stdout), h.stdout
    assert len(_bag_states(bag).t) > 0
