"""``rc2 topic | node | param`` against a running simulator (issue 3, Topic tools: "the topic tools
work against a running sim"), plus the message helpers they are built on."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest
import yaml

from rc2_bringup.launch import allocate_domain_id
from rc2_bringup.topic_cli import ToolError, get_message, message_to_yaml, set_message_fields
from tests.integration.conftest import ROOT, launch_env

pytestmark = pytest.mark.integration

SIM_RATE_HZ = 200.0  # free-running, paced at real time: light on a shared 2-core machine
CLOCK_EVERY = 10     # set on the sim below: /clock every 10 steps -> 20 Hz
# start-up of the sim (pybullet + Pinocchio imports) and of each CLI process on loaded cores
STARTUP_TIMEOUT_S = 60.0
CLI_TIMEOUT_S = 30.0
# `rc2 topic hz` measures wall-clock rate: the sim paces itself to real time, but scheduling on
# a loaded machine jitters it; 30 % still tells 20 Hz from 10 or 200 Hz.
HZ_REL_TOL = 0.3


@pytest.fixture(scope="module")
def sim_env():
    domain, fd = allocate_domain_id()  # the launcher's pool: no other test shares this domain
    env = launch_env()
    env["ROS_DOMAIN_ID"] = str(domain)
    proc = subprocess.Popen(
        [sys.executable, "-m", "rc2_sim.nodes.sim_node", "--ros-args", "-p", "lockstep:=false",
         "-p", f"rate_hz:={SIM_RATE_HZ}", "-p", "expected_subscribers:=0", "-p", "real_time_factor:=1.0",
         "-p", f"clock_every:={CLOCK_EVERY}"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        ready = False
        while time.monotonic() < deadline and not ready:
            out = rc2(env, "node", "list", check=False)
            ready = "/sim" in out.stdout.split()
        assert ready, "sim did not appear in `rc2 node list`"
        yield env
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)
        os.close(fd)
        assert proc.returncode is not None


def rc2(env: dict[str, str], *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    res = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", *args], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=CLI_TIMEOUT_S)
    if check:
        assert res.returncode == 0, (args, res.stdout, res.stderr)
    return res


def eventually(env: dict[str, str], args: tuple[str, ...], want: str) -> str:
    """Repeat a listing until it shows ``want``: a list ends once discovery looks settled, which on
    a loaded machine can be before every endpoint of the sim is known (as with ros2 --no-daemon)."""
    deadline = time.monotonic() + CLI_TIMEOUT_S
    out = ""
    while time.monotonic() < deadline:
        out = rc2(env, *args).stdout
        if want in out:
            return out
    pytest.fail(f"`rc2 {' '.join(args)}` never showed {want!r}:\n{out}")


def test_topic_list_and_info(sim_env):
    out = eventually(sim_env, ("topic", "list", "-t"), "/joint_states [sensor_msgs/msg/JointState]").splitlines()
    assert "/joint_states [sensor_msgs/msg/JointState]" in out
    assert "/clock [rosgraph_msgs/msg/Clock]" in out
    assert not [t for t in out if t.startswith("/_")]  # hidden topics only with --include-hidden-topics
    info = rc2(sim_env, "topic", "info", "/joint_states", "-v").stdout
    assert "Type: sensor_msgs/msg/JointState" in info
    assert "Publisher count: 1" in info
    assert "Node name: sim" in info and "Reliability: RELIABLE" in info
    missing = rc2(sim_env, "topic", "info", "/no_such_topic", "--spin-time", "0.5", check=False)
    assert missing.returncode == 1 and "Unknown topic '/no_such_topic'" in missing.stderr


def test_topic_echo_prints_yaml_documents(sim_env):
    out = rc2(sim_env, "topic", "echo", "/joint_states", "-n", "3", "--timeout", "20").stdout
    docs = [d for d in out.split("---\n") if d.strip()]
    assert len(docs) == 3 and out.endswith("---\n")
    msgs = [yaml.safe_load(d) for d in docs]
    assert all(m["name"] == ["joint1", "joint2"] and len(m["position"]) == 2 for m in msgs)
    stamps = [m["header"]["stamp"]["sec"] * 10**9 + m["header"]["stamp"]["nanosec"] for m in msgs]
    assert stamps == sorted(stamps) and len(set(stamps)) == 3
    once = rc2(sim_env, "topic", "echo", "/joint_states", "--once", "--field", "position").stdout
    assert len(yaml.safe_load(once.split("---\n")[0])) == 2


def test_topic_hz_measures_the_clock_rate(sim_env):
    out = rc2(sim_env, "topic", "hz", "/clock", "--duration", "3.5").stdout
    rates = [float(x) for x in re.findall(r"average rate: ([\d.]+)", out)]
    assert rates, out
    expected = SIM_RATE_HZ / CLOCK_EVERY
    assert abs(rates[-1] - expected) <= HZ_REL_TOL * expected, out


def test_topic_pub_drives_the_sim(sim_env):
    pub = subprocess.Popen(
        [sys.executable, "-m", "rc2_bringup.cli", "topic", "pub", "/joint_commands", "sensor_msgs/msg/JointState",
         "{name: [joint1, joint2], effort: [1.5, 0.0]}", "-r", "50"],
        cwd=ROOT, env=sim_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + CLI_TIMEOUT_S
        applied = False
        while time.monotonic() < deadline and not applied:
            out = rc2(sim_env, "topic", "echo", "/joint_states", "--field", "effort", "-n", "5").stdout
            applied = any(yaml.safe_load(d) == [1.5, 0.0] for d in out.split("---\n") if d.strip())
        assert applied, "the sim never applied the published effort"
    finally:
        pub.send_signal(signal.SIGINT)
        text, _ = pub.communicate(timeout=CLI_TIMEOUT_S)
    assert "publisher: beginning loop" in text and "publishing #1: sensor_msgs.msg.JointState(" in text


def test_topic_pub_once_waits_for_a_subscriber(sim_env):
    res = rc2(sim_env, "topic", "pub", "--once", "/joint_commands", "sensor_msgs/msg/JointState",
              "{name: [joint1, joint2], effort: [0.0, 0.0]}", "--timeout", "20")
    assert res.stdout.count("publishing #") == 1


def test_node_list_and_info(sim_env):
    names = eventually(sim_env, ("node", "list"), "/sim").split()
    assert "/sim" in names and not [n for n in names if n.startswith("/_")]
    info = eventually(sim_env, ("node", "info", "/sim"), "    /joint_states: sensor_msgs/msg/JointState")
    assert "  Publishers:\n" in info and "    /joint_states: sensor_msgs/msg/JointState" in info
    assert "    /joint_commands: sensor_msgs/msg/JointState" in info.split("  Publishers:")[0]


def test_param_list_get_dump(sim_env):
    names = eventually(sim_env, ("param", "list", "/sim"), "  rate_hz").splitlines()
    assert "  rate_hz" in names and "  camera.enabled" in names
    assert rc2(sim_env, "param", "get", "/sim", "rate_hz").stdout.strip() == f"Double value is: {SIM_RATE_HZ}"
    assert rc2(sim_env, "param", "get", "/sim", "lockstep").stdout.strip() == "Boolean value is: False"
    assert rc2(sim_env, "param", "get", "/sim", "clock_every", "--hide-type").stdout.strip() == str(CLOCK_EVERY)
    dump = yaml.safe_load(rc2(sim_env, "param", "dump", "/sim").stdout)
    p = dump["/sim"]["ros__parameters"]
    assert p["rate_hz"] == SIM_RATE_HZ and p["camera"]["enabled"] is False and p["gravity"] == [0.0, 0.0, -9.81]
    missing = rc2(sim_env, "param", "get", "/ghost", "x", "--spin-time", "0.5", check=False)
    assert missing.returncode == 1 and "Node not found: /ghost" in missing.stderr


# --- message helpers (no ROS graph) ---------------------------------------------------------------


def test_set_message_fields_and_yaml():
    cls = get_message("sensor_msgs/msg/JointState")
    msg = cls()
    set_message_fields(msg, yaml.safe_load("{header: {frame_id: base}, name: [joint1], effort: [1]}"))
    assert msg.effort.tolist() == [1.0] and msg.header.frame_id == "base"
    assert yaml.safe_load(message_to_yaml(msg))["effort"] == [1.0]
    wrench = get_message("geometry_msgs/WrenchStamped")()
    set_message_fields(wrench, {"header": {"stamp": "now"}, "wrench": {"force": {"x": 2}}})
    assert wrench.wrench.force.x == 2.0 and wrench.header.stamp.sec > 0
    for bad, text in [({"nope": 1}, "nope: no such field"), ({"effort": "x"}, "effort: expected a list"),
                      ({"effort": ["a"]}, "effort: expected a number")]:
        with pytest.raises(ToolError, match=text):
            set_message_fields(cls(), bad)
    with pytest.raises(ToolError, match="invalid"):
        get_message("sensor_msgs/msg/Nope")
