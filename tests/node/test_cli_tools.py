"""``rc2 topic | node | param`` against a small publisher in a private context (issue 10, Tools under
load; issue 17, ros2-compatible CLI): complete lists, quiet exits on SIGTERM and closed pipes, and
each form documented in docs/cli.md. ROS domain key 260."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.support import PrivateRos, domain_id, ros_env, use_domain, waiter

ROOT = Path(__file__).resolve().parents[2]
DOMAIN_KEY = 260
EXTRA_TOPICS = [f"/load/t{i:02d}" for i in range(12)]  # enough endpoints that a partial list shows
CHAT_HZ = 20.0
# a CLI process imports rclpy and discovers the graph: seconds on a loaded 2-core machine
CLI_TIMEOUT_S = 40.0
wait = waiter(20.0)


class Graph:
    """A publisher node: /chat (String), /js (JointState), 12 idle topics, and some parameters."""

    def __init__(self) -> None:
        from rclpy.node import Node
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        self.domain = domain_id(DOMAIN_KEY)
        use_domain()  # localhost discovery, like the CLI processes
        self.ros = PrivateRos(domain_id=self.domain)
        node = Node("talker", context=self.ros.context)
        self.node = self.ros.add(node)
        self.count = 0
        self.chat = node.create_publisher(String, "chat", QoSProfile(depth=10))
        self.js = node.create_publisher(JointState, "js", QoSProfile(depth=10))
        self.extra = [node.create_publisher(String, t, 10) for t in EXTRA_TOPICS]
        node.declare_parameter("rate_hz", 100.0)
        node.declare_parameter("gains.kp", [1.0, 2.0])
        node.declare_parameter("label", "abc")

        def tick() -> None:
            self.count += 1
            self.chat.publish(String(data=f"hello {self.count}"))
            m = JointState(name=["joint1", "joint2"], position=[0.1 * self.count, -0.5], velocity=[1.0, 2.0])
            m.header.stamp.sec, m.header.frame_id = self.count, "base"
            self.js.publish(m)

        node.create_timer(1.0 / CHAT_HZ, tick)
        self.ros.start()

    def env(self) -> dict[str, str]:
        env = ros_env(self.domain)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
        return env


@pytest.fixture(scope="module")
def graph() -> Iterator[Graph]:
    g = Graph()
    try:
        assert wait(lambda: g.count > 5)
        yield g
    finally:
        g.ros.close()


def rc2(graph: Graph, *args: str, check: bool = True, **kw: Any) -> subprocess.CompletedProcess[str]:
    res = subprocess.run([sys.executable, "-m", "rc2_bringup.cli", *args], cwd=ROOT, env=graph.env(),
                         capture_output=True, text=True, timeout=CLI_TIMEOUT_S, **kw)
    if check:
        assert res.returncode == 0, (args, res.stdout, res.stderr)
    return res


def tool(graph: Graph, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """``rc2 ARGS`` in this process (its own rclpy context, the graph's domain): no interpreter start-up."""
    import contextlib
    import io

    from rc2_bringup import cli

    out, err = io.StringIO(), io.StringIO()
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(graph.domain)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(list(args))
    finally:
        if old is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = old
    res = subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
    if check:
        assert code == 0, (args, res.stdout, res.stderr)
    return res


def popen(graph: Graph, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "rc2_bringup.cli", *args], cwd=ROOT, env=graph.env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# --- Tools under load ------------------------------------------------------------------------------


def test_topic_list_is_complete_at_the_first_call(graph: Graph) -> None:
    out = rc2(graph, "topic", "list").stdout.split()
    assert set(EXTRA_TOPICS) | {"/chat", "/js", "/rosout", "/parameter_events"} <= set(out)
    assert rc2(graph, "topic", "list", "-c").stdout.strip() == str(len(out))


def test_node_list_and_topic_info_complete(graph: Graph) -> None:
    assert "/talker" in rc2(graph, "node", "list").stdout.split()
    info = rc2(graph, "topic", "info", "/chat").stdout
    assert "Type: std_msgs/msg/String" in info and "Publisher count: 1" in info


def test_scenarios_into_a_closed_pipe_exits_141_quietly(graph: Graph) -> None:
    res = subprocess.run(f"'{sys.executable}' -m rc2_bringup.cli scenarios | head -2; exit ${{PIPESTATUS[0]}}",
                         shell=True, executable="/bin/bash", cwd=ROOT, env=graph.env(), capture_output=True,
                         text=True, timeout=CLI_TIMEOUT_S)
    assert len(res.stdout.splitlines()) == 2
    assert res.returncode == 128 + signal.SIGPIPE and res.stderr == "", res.stderr


def test_echo_into_a_closed_pipe_exits_141_quietly(graph: Graph) -> None:
    p = popen(graph, "topic", "echo", "/chat")
    assert p.stdout is not None
    first = p.stdout.readline()  # what `| head -1` reads before it exits
    p.stdout.close()
    _, err = p.communicate(timeout=CLI_TIMEOUT_S)
    assert first.startswith("data: hello")
    assert p.returncode == 128 + signal.SIGPIPE and "Traceback" not in err, err


@pytest.mark.parametrize("args", [("topic", "echo", "/chat"), ("node", "info", "/nobody", "--spin-time", "60")])
def test_sigterm_exits_143_quietly(graph: Graph, args: tuple[str, ...]) -> None:
    """While printing messages, and while waiting on discovery for a node that never comes."""
    p = popen(graph, *args)
    assert p.stdout is not None
    if args[1] == "echo":
        assert p.stdout.readline().startswith("data: hello")  # subscribed and spinning
    else:
        time.sleep(3.0)  # imported rclpy and spinning in discovery (bounded by its 60 s spin time)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=CLI_TIMEOUT_S)
    assert p.returncode == 128 + signal.SIGTERM
    assert "Traceback" not in err and "Exception" not in err, err


# --- ros2-compatible forms (docs/cli.md) -----------------------------------------------------------


def docs(out: str) -> list[str]:
    return [d for d in out.split("---\n") if d.strip()]


def test_echo_yaml_as_ros2(graph: Graph) -> None:
    (doc,) = docs(tool(graph, "topic", "echo", "/js", "--once").stdout)
    lines = doc.splitlines()
    # block style, fields in definition order, arrays as YAML lists (ros2cli's message_to_yaml)
    assert lines[:3] == ["header:", "  stamp:", "    sec: " + lines[2].split(": ")[1]]
    assert lines[4:] == ["  frame_id: base", "name:", "- joint1", "- joint2", "position:",
                         "- " + lines[9][2:], "- -0.5", "velocity:", "- 1.0", "- 2.0", "effort: []"]


def test_echo_no_arr_no_str(graph: Graph) -> None:
    (doc,) = docs(tool(graph, "topic", "echo", "/js", "--once", "--no-arr", "--no-str").stdout)
    assert "  frame_id: '<string length: <4>>'" in doc
    assert "name: '<sequence type: string, length: 2>'" in doc
    assert "effort: '<sequence type: double, length: 0>'" in doc


def test_echo_csv_times_field_filter(graph: Graph) -> None:
    rows = tool(graph, "topic", "echo", "/js", "--csv", "-n", "3").stdout.splitlines()
    assert len(rows) == 3
    for row in rows:
        # the empty effort array is an empty last field, as message_to_csv writes it
        sec, nsec, frame, n1, n2, q1, q2, v1, v2, effort = row.split(",")
        assert (nsec, frame, n1, n2, q2, v1, v2, effort) == ("0", "base", "joint1", "joint2", "-0.5", "1.0", "2.0", "")
        assert float(q1) == pytest.approx(0.1 * int(sec), abs=1e-9)  # published as 0.1 * count
    out = tool(graph, "topic", "echo", "/js", "--times", "2", "--field", "velocity").stdout
    assert docs(out) == ["[1.0, 2.0]\n"] * 2
    out = tool(graph, "topic", "echo", "/js", "--once", "--field", "header.stamp.sec", "--filter", "m % 5 == 0").stdout
    assert int(docs(out)[0]) % 5 == 0
    out = tool(graph, "topic", "echo", "/chat", "--once", "--filter", "m.data.endswith('0')").stdout
    assert docs(out)[0].startswith("data: hello") and docs(out)[0].strip().endswith("0")


def test_echo_qos_flags(graph: Graph) -> None:
    out = tool(graph, "topic", "echo", "/chat", "--once", "--qos-reliability", "best_effort", "--qos-depth", "3",
              "--qos-history", "keep_last", "--qos-durability", "volatile").stdout
    assert docs(out)[0].startswith("data: hello")
    # a reliable subscription, a transient-local one: the publisher is volatile, so no match (ros2 too)
    res = tool(graph, "topic", "echo", "/chat", "--once", "--qos-durability", "transient_local",
              "--qos-reliability", "reliable", "--timeout", "2", check=False)
    assert res.returncode == 1 and res.stdout == ""


def test_topic_type_find_info_verbose(graph: Graph) -> None:
    assert tool(graph, "topic", "type", "/js").stdout == "sensor_msgs/msg/JointState\n"
    assert tool(graph, "topic", "find", "sensor_msgs/msg/JointState").stdout == "/js\n"
    found = tool(graph, "topic", "find", "std_msgs/String", "-c").stdout
    assert found == f"{1 + len(EXTRA_TOPICS)}\n"
    info = tool(graph, "topic", "info", "/chat", "-v").stdout
    assert info.startswith("Type: std_msgs/msg/String\n\nPublisher count: 1\n\nNode name: talker\n")
    assert "  Lifespan: Infinite\n  Deadline: Infinite\n" in info
    assert "  Liveliness lease duration: Infinite\n" in info


def test_topic_bw_and_delay(graph: Graph) -> None:
    out = tool(graph, "topic", "bw", "/chat", "--duration", "2.5").stdout
    assert out.startswith("Subscribed to [/chat]\n")
    # "hello NN" in CDR: 4-byte encapsulation + 4-byte length + 8 or 9 chars + NUL = 17-18 bytes, padded
    sizes = re.findall(r"Message size mean: (\d+) B min: (\d+) B max: (\d+) B", out)
    assert sizes and all(16 <= int(x) <= 24 for x in sizes[-1]), out
    rate = float(re.findall(r"([\d.]+) B/s from", out)[-1])
    assert CHAT_HZ * 16 * 0.5 < rate < CHAT_HZ * 24 * 1.5, out  # jitter of a loaded machine
    out = tool(graph, "topic", "delay", "/js", "--duration", "2.5").stdout
    # stamps are the publish count (1, 2, ... s since 1970): the delay is about the wall clock time
    delay = float(re.findall(r"average delay: ([\d.]+)", out)[-1])
    assert abs(delay - time.time()) < 3600.0, out


def test_param_set_describe_load_delete(graph: Graph, tmp_path: Path) -> None:
    assert tool(graph, "param", "set", "/talker", "rate_hz", "250.0").stdout == "Set parameter successful\n"
    assert tool(graph, "param", "get", "/talker", "rate_hz").stdout == "Double value is: 250.0\n"
    bad = tool(graph, "param", "set", "/talker", "rate_hz", "fast", check=False)
    assert bad.returncode == 1 and bad.stderr.startswith("Setting parameter failed")
    desc = tool(graph, "param", "describe", "/talker", "gains.kp", "label").stdout
    assert desc == ("Parameter name: gains.kp\n  Type: double array\n  Constraints:\n"
                    "Parameter name: label\n  Type: string\n  Constraints:\n")
    f = tmp_path / "p.yaml"
    f.write_text("/talker:\n  ros__parameters:\n    gains:\n      kp: [5.0, 6.0]\n    label: xyz\n")
    out = tool(graph, "param", "load", "/talker", str(f)).stdout
    assert out == "Set parameter gains.kp successful\nSet parameter label successful\n"
    assert list(graph.node.get_parameter("gains.kp").value) == [5.0, 6.0]
    assert graph.node.get_parameter("label").value == "xyz"
    dump = tool(graph, "param", "dump", "/talker").stdout
    assert "    gains:\n      kp:\n      - 5.0\n      - 6.0\n" in dump
    # a declared parameter cannot be deleted unless dynamic typing allows it (rclpy refuses)
    res = tool(graph, "param", "delete", "/talker", "label", check=False)
    assert res.returncode == 1 and res.stderr.startswith("Deleting parameter failed")


def test_echo_truncation_and_flow_style(graph: Graph) -> None:
    (doc,) = docs(tool(graph, "topic", "echo", "/js", "--once", "-l", "1", "--flow-style").stdout)
    # flow style, each array cut after one element with '...', strings after one character
    assert re.fullmatch(r"\{header: \{stamp: \{sec: \d+, nanosec: 0\}, frame_id: b\.\.\.\}, "
                        r"name: \[j\.\.\., '\.\.\.'\], position: \[[\d.]+, '\.\.\.'\], "
                        r"velocity: \[1\.0, '\.\.\.'\], effort: \[\]\}\n", doc), doc
    (doc,) = docs(tool(graph, "topic", "echo", "/chat", "--once", "-l", "2", "--full-length").stdout)
    assert doc.startswith("data: hello ")  # --full-length wins over --truncate-length


def test_node_info_and_param_list_types(graph: Graph) -> None:
    info = tool(graph, "node", "info", "/talker").stdout
    assert info.startswith("/talker\n  Subscribers:\n")
    assert "    /chat: std_msgs/msg/String\n" in info.split("  Publishers:")[1]
    out = tool(graph, "param", "list", "/talker", "--param-type").stdout
    assert "  gains.kp (type: double array)\n" in out and "  label (type: string)\n" in out
