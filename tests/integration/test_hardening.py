"""The run that cannot lie (issue: hardening): every shortfall of a run is found, said and turns into a failure.

Real nodes through ``rc2 launch`` on short runs of ``planar_2r_free_swing`` (sim + zero-torque controller).
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.integration.conftest import ROOT, LaunchHandle, launch_env

pytestmark = pytest.mark.integration

LINE_TIMEOUT_S = 60.0  # process start-up and discovery on a loaded 2-core machine
RUN_TIMEOUT_S = 120.0
SCENARIO = "planar_2r_free_swing"


def launch_sync(args: list[str], env: dict[str, str] | None = None, timeout: float = RUN_TIMEOUT_S,
                preexec_fn=None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rc2_bringup.cli", "launch", *args], cwd=ROOT,
                          env=env or launch_env(), capture_output=True, text=True, timeout=timeout,
                          preexec_fn=preexec_fn)


def test_a_duration_between_steps_ends_at_the_nearest_step(run_scenario, tmp_path: Path) -> None:
    """--duration 1.0004 at 1 kHz: the sim and the launcher agree on step 1000 (no wait for a time never reached)."""
    res = run_scenario(SCENARIO, duration=1.0004, timeout_s=RUN_TIMEOUT_S)
    assert res.returncode == 0, res.stdout
    js = res.bag.joint_states()
    assert len(js.t) == 1001 and js.stamp_ns[-1] == 1_000_000_000
    assert "/joint_states 1001/1001 steps" in res.stdout and "/joint_commands 1000/1000 steps" in res.stdout
    # rc2 bag info prints the same counts from the run files kept beside the bag, and warns on a shortfall
    import shutil

    import yaml

    out = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", "bag", "info", str(res.bag_dir)], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "Lockstep steps:" in out.stdout and "/joint_states 1001/1001 steps" in out.stdout
    assert "warning" not in out.stderr
    short = tmp_path / "claims_more"
    shutil.copytree(res.bag_dir, short)
    exp = short / "launch" / "expected_steps.yaml"
    plan = yaml.safe_load(exp.read_text())
    plan[0]["final_k"] += 5  # a run that should have gone 5 steps further
    exp.write_text(yaml.safe_dump(plan))
    out = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", "bag", "info", str(short)], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert "warning: /joint_states holds 1001 of the 1006 steps" in out.stderr, out.stderr


@pytest.mark.parametrize(("sets", "reason"), [
    (["sim.initial_position=[0.1, 0.2, 0.3]"], "'initial_position' has 3 values for the 2 joints"),
    (["controller.law=pd", "controller.gains.kp=[1.0, 2.0, 3.0]"], "kp"),
    (["controller.setpoint.position=[1.0]"], "setpoint.position"),
    (["sim.fault.joint=elbow", "sim.fault.type=total"], "'fault.joint' = 'elbow' is not one of the joints"),
    (["sim.robot=planar_3r"], "joints"),
    (["sim.robot=no_such_robot"], "no_such_robot"),
])
def test_configuration_errors_are_found_before_anything_starts(tmp_path: Path, sets: list[str], reason: str) -> None:
    bag = tmp_path / "deep" / "bag"
    args = [SCENARIO, "--record", str(bag)]
    for s in sets:
        args += ["--set", s]
    out = launch_sync(args)
    assert out.returncode == 2, out.stdout + out.stderr
    assert reason in out.stderr, out.stderr
    assert "started" not in out.stdout  # nothing ran
    assert not (tmp_path / "deep").exists()  # and no empty bag directory was left behind


def test_a_record_directory_under_a_file_is_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("x")
    out = launch_sync([SCENARIO, "--record", str(tmp_path / "afile" / "bag")])
    assert out.returncode == 2 and "is a file, not a directory" in out.stderr, out.stderr
    assert "Traceback" not in out.stderr


def test_a_module_without_main_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nomain.yaml"
    path.write_text("robot: planar_2r\nduration: 1.0\nrecord: none\nnodes:\n  - module: rc2_core.timebase\n")
    out = launch_sync([str(path)])
    assert out.returncode == 2 and "has no main(argv)" in out.stderr, out.stderr


def test_two_runs_sharing_a_domain_refuse_to_drive_each_other(tmp_path: Path) -> None:
    """ROS_DOMAIN_ID set by hand for two runs: the simulators see each other and refuse, non-zero, saying why."""
    from rc2_bringup.launch import allocate_domain_id

    domain, fd = allocate_domain_id()
    try:
        env = dict(launch_env(), ROS_DOMAIN_ID=str(domain))
        args = [SCENARIO, "--duration", "30", "--no-record", "--set", "sim.startup_timeout_s=30.0"]
        a = LaunchHandle(args, env)
        b = LaunchHandle(args, env)
        codes = (a.wait(RUN_TIMEOUT_S), b.wait(RUN_TIMEOUT_S))
        out = a.stdout + b.stdout
        assert any(c != 0 for c in codes), out
        assert "another node also publishes /joint_states" in out or "another node also publishes /clock" in out, out
        for h in (a, b):
            h.assert_no_children_left()
    finally:
        os.close(fd)


def test_a_user_subscriber_started_first_does_not_let_the_bag_lose_state_zero(tmp_path: Path) -> None:
    """A `rc2 topic echo /joint_states` running before the launch is not one of the named participants."""
    from rc2_bringup.launch import allocate_domain_id

    domain, fd = allocate_domain_id()
    echo = subprocess.Popen([sys.executable, "-m", "rc2_bringup.cli", "topic", "echo", "/joint_states"],
                            cwd=ROOT, env=dict(launch_env(), ROS_DOMAIN_ID=str(domain)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        h = LaunchHandle([SCENARIO, "--duration", "0.5", "--record", str(tmp_path / "bag")],
                         dict(launch_env(), ROS_DOMAIN_ID=str(domain)))
        assert h.wait(RUN_TIMEOUT_S) == 0, h.stdout
        assert "/joint_states 501/501 steps" in h.stdout and "/joint_commands 500/500 steps" in h.stdout, h.stdout
        h.assert_no_children_left()
    finally:
        echo.send_signal(signal.SIGINT)
        echo.wait(10)
        os.close(fd)


def test_a_full_disk_is_a_failed_run_naming_the_bag(tmp_path: Path) -> None:
    """Files may not grow past 100 kB (a disk that fills): the recorder fails, so does the run, and says why."""

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of death by signal

    bag = tmp_path / "bag"
    out = launch_sync([SCENARIO, "--duration", "3", "--record", str(bag)], preexec_fn=small_files)
    text = out.stdout + out.stderr
    assert out.returncode == 1, text
    assert "clean run" not in text
    assert str(bag) in text and ("incomplete" in text or "misses" in text or "not finalised" in text), text


def test_sigint_during_start_up_is_quiet_and_names_no_missing_bag(launch, tmp_path: Path) -> None:
    h = launch(SCENARIO, "--record", str(tmp_path / "bag"))
    h.wait_for(r"^\[launch\] started controller", LINE_TIMEOUT_S)
    h.signal(signal.SIGINT)
    code = h.wait(RUN_TIMEOUT_S)
    assert code == 130, h.stdout
    assert "Traceback" not in h.stdout and "KeyboardInterrupt" not in h.stdout, h.stdout


def test_sighup_shuts_down_like_sigterm(launch, tmp_path: Path) -> None:
    h = launch(SCENARIO, "--duration", "60", "--no-record")
    h.wait_for(r"^\[launch\] graph ready", LINE_TIMEOUT_S)
    h.signal(signal.SIGHUP)
    assert h.wait(RUN_TIMEOUT_S) == 128 + signal.SIGHUP, h.stdout
    assert "received SIGHUP" in h.stdout


def test_a_dead_optional_controller_leaves_the_sim_in_its_safe_behaviour_at_full_rate(launch, tmp_path: Path) -> None:
    """The (not required) controller is killed mid-run: the sim says so and finishes at full rate,
    not at one step per lockstep timeout (here 5 s: 20 s of sim would take over a day).

    20 s of sim: the lockstep pair steps at 1-3 k steps/s here, so the kill lands well inside the run."""
    scen = tmp_path / "optional_controller.yaml"
    scen.write_text((ROOT / "config" / "scenarios" / f"{SCENARIO}.yaml").read_text().replace(
        "      publish_reference: false\n    required: true", "      publish_reference: false\n    required: false"))
    h = launch(str(scen), "--duration", "20", "--no-record")
    m = h.wait_for(r"^\[launch\] started controller \(pid (\d+)\)", LINE_TIMEOUT_S)
    h.wait_for(r"^\[launch\] graph ready", LINE_TIMEOUT_S)
    os.killpg(int(m.group(1)), signal.SIGKILL)
    code = h.wait(RUN_TIMEOUT_S)  # the whole run, killed controller included, within two minutes
    assert "no /joint_commands publisher left" in h.stdout, h.stdout
    assert "duration reached" in h.stdout
    assert code == 1  # a node crashed: never a clean run


def test_stale_run_directories_of_killed_launchers_are_removed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SIGKILL of a launcher leaves its temporary directory; the next launcher removes it (and no live one's)."""
    import tempfile

    from rc2_bringup import launch as launch_mod

    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f"{launch_mod.RUN_DIR_PREFIX}{dead.pid}-abcd"
    alive = tmp_path / f"{launch_mod.RUN_DIR_PREFIX}{os.getpid()}-efgh"
    for d in (stale, alive):
        (d / "params").mkdir(parents=True)
    launch_mod.remove_stale_run_dirs()
    assert not stale.exists() and alive.exists()
