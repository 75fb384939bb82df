"""``rc2 topic | node | param`` against a small publisher in a private context (issue 10, Tools under
load; issue 17, ros2-compatible CLI): complete lists, quiet exits on SIGTERM and closed pipes, and
each form documented in docs/cli.md. ROS domain key 260."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.support import PrivateRos, domain_id, ros_env, waiter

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
