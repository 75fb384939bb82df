"""The ``sim`` node for a mobile base (``base: mobile`` robots): the lockstep loop around a MobileBaseHost.

``python -m rc2_sim.nodes.sim_node`` (and ``module: sim`` in a scenario) starts this node when the
robot's YAML says ``base: mobile``; it keeps the name ``sim``, the :class:`~rc2_sim.nodes.sim_node.SimParams`
that apply to a base (rate, lockstep, timeouts, max time, clock, obstacles for the scan) and adds
``mobile.*`` / ``scan.*`` (:mod:`rc2_sim.nodes.mobile_host`).

Lockstep, as for an arm: state k (wheel ``joint_states``, ``ground_truth/odom``, ``scan`` when due) is
stamped t_k = k / rate_hz; the node waits for the ``cmd_vel`` (TwistStamped) stamped t_k (nearest step,
within half a step), republishing the state while it is unanswered, then integrates the base over
[t_k, t_k+1). Start-up: the named participants' ``joint_states`` subscriptions and a ``cmd_vel``
publisher, within ``startup_timeout_s``. A lockstep timeout keeps the last valid command (zero after
``mobile.cmd_vel_timeout_s``) for that step and is counted.

References: docs/mobile.md (hosting a base), docs/architecture.md (time and lockstep).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from typing import Any

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from rc2_core import rosutil
from rc2_core.timebase import final_step, step_ns
from rc2_sim.nodes.mobile_host import MobileBaseHost
from rc2_sim.nodes.sim_params import GraphError, ObstacleParams, SimParams
from rc2_sim.physics import Obstacle


class MobileSimNode(Node):
    """The simulator of a mobile base (see module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim", **kwargs)
        self.log = self.get_logger()  # type: ignore[no-untyped-call]
        self.p: SimParams = rosutil.declare_params(self, SimParams)
        obstacles = []
        for name in self.p.obstacles:
            o: ObstacleParams = rosutil.declare_params(self, ObstacleParams, f"obstacle.{name}.")
            if len(o.position) != 3 or len(o.size) != 3:
                raise rosutil.ParameterError(f"node 'sim': obstacle.{name}.position and .size need 3 values")
            obstacles.append(Obstacle(name, o.shape, (o.position[0], o.position[1], o.position[2]),
                                      size=(o.size[0], o.size[1], o.size[2]), radius=o.radius, length=o.length))
        self.diag = rosutil.Diagnostics(self, hardware_id=f"mobile:{self.p.robot}")
        self.host = MobileBaseHost(self, self.p.robot, tuple(obstacles), diag=self.diag)
        self.dt = 1.0 / self.p.rate_hz
        self._half_ns = round(0.5e9 / self.p.rate_hz)
        self.clock_every = self.p.clock_every or max(1, round(self.p.rate_hz / 100.0))
        self.clock_pub = self.create_publisher(Clock, self.p.clock_topic, rosutil.CLOCK_QOS)
        self.clock_msg = Clock()
        self.cmd_topic = self.resolve_topic_name("cmd_vel")
        self.state_topic = self.host.state_pub.topic_name
        self.final_k = final_step(self.p.max_time_s, self.p.rate_hz) if self.p.max_time_s > 0 else -1
        self.counts = {"lockstep_timeouts": 0, "republished_states": 0}
        self.exit_status = 0
        self._stop = threading.Event()
        self._t_start = time.monotonic()
        self.log.info(f"mobile base {self.p.robot} ({self.host.p.kind}, {self.host.p.fidelity}), "
                      f"{self.p.rate_hz:g} Hz, {'lockstep' if self.p.lockstep else 'free-running'}")

    def _running(self) -> bool:
        return self.context.ok() and not self._stop.is_set()

    def _deadline(self) -> float:
        return self._t_start + self.p.startup_timeout_s if self.p.startup_timeout_s > 0 else math.inf

    def _missing(self) -> list[str]:
        out = []
        readers = {rosutil.fq_node_name(i.node_name, i.node_namespace)
                   for i in self.get_subscriptions_info_by_topic(self.state_topic)}
        absent = [n for n in self.p.expected_nodes if n not in readers]
        if absent:
            out.append(f"a {self.state_topic} subscription of {', '.join(absent)}")
        if self.host.state_pub.get_subscription_count() < max(self.p.expected_subscribers,
                                                               self.count_subscribers(self.state_topic)):
            out.append(f"matching of {self.state_topic} to its subscribers")
        if self.p.lockstep and self.count_publishers(self.cmd_topic) < 1:
            out.append(f"a {self.cmd_topic} publisher (set lockstep:=false to free-run)")
        return out

    def _publish_clock(self, t_ns: int) -> None:
        self.clock_msg.clock = rosutil.stamp_ns_to_msg(t_ns)
        self.clock_pub.publish(self.clock_msg)

    def run(self) -> int:
        try:
            self._run()
        except GraphError as exc:
            self.log.error(str(exc))
            self.exit_status = 1
        except Exception:
            if self._running():
                raise
        return self.exit_status

    def _run(self) -> None:
        while self._running():
            missing = self._missing()
            if not missing:
                break
            if time.monotonic() > self._deadline():
                raise GraphError(f"start-up timeout ({self.p.startup_timeout_s:g} s): still waiting for "
                                 + "; ".join(missing))
            time.sleep(0.005)
        answered_once = False
        k = 0
        wall0 = time.monotonic()
        while self._running():
            t_ns = step_ns(k, self.p.rate_hz)
            self.host.publish_state(t_ns)
            if k % self.clock_every == 0:
                self._publish_clock(t_ns)
            if 0 <= self.final_k <= k:
                self._publish_clock(t_ns)
                self.log.info(f"max_time_s {self.p.max_time_s} reached after {k} steps")
                while self.p.at_max_time == "idle" and self._running():
                    self._stop.wait(0.2)
                    self._publish_clock(t_ns)
                return
            if self.p.lockstep:
                deadline = time.monotonic() + self.p.lockstep_timeout_s
                due = time.monotonic() + self.p.republish_period_s
                while not self.host.wait_command(t_ns, 0.05, self._half_ns):
                    if not self._running():
                        return
                    now = time.monotonic()
                    if now >= due:
                        due = now + self.p.republish_period_s
                        self.host.publish_state(t_ns)  # asked again, same stamp
                        self.counts["republished_states"] += 1
                    if not answered_once:
                        if now > self._deadline():
                            raise GraphError(f"start-up timeout ({self.p.startup_timeout_s:g} s): no {self.cmd_topic}"
                                             f" answered the state at t = {t_ns * 1e-9:.4f} s (a lockstep controller "
                                             "stamps its TwistStamped with the state's header.stamp)")
                        deadline = now + self.p.lockstep_timeout_s
                        continue
                    if now >= deadline:
                        self.counts["lockstep_timeouts"] += 1
                        self.log.warning(f"no {self.cmd_topic} for t = {t_ns * 1e-9:.4f} s within "
                                         f"{self.p.lockstep_timeout_s} s: last valid command for this step "
                                         f"({self.counts['lockstep_timeouts']} so far)")
                        self.diag.set("warn", "lockstep timeout", t_ns * 1e-9, **self.counts)
                        break
                else:
                    answered_once = True
            self.host.step(self.dt)
            k += 1
            if not self.p.lockstep and self.p.real_time_factor > 0:
                delay = wall0 + k * self.dt / self.p.real_time_factor - time.monotonic()
                if delay > 0:
                    time.sleep(delay)

    def close(self) -> None:
        self._stop.set()
        self.host.close()


def spin(node: Node) -> int:
    """The executor (cmd_vel, services) in a thread, the stepping loop here; the exit status."""
    assert isinstance(node, MobileSimNode)
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)

    def _spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass

    thread = threading.Thread(target=_spin, name="mobile-sim-executor", daemon=True)
    thread.start()
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        previous = {s: signal.signal(s, lambda _s, _f: node._stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return node.run()
    finally:
        node._stop.set()
        executor.shutdown(timeout_sec=1.0)
        thread.join(timeout=1.0)
        for s, h in previous.items():
            signal.signal(s, h)
