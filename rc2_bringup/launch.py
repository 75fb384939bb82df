"""``rc2 launch SCENARIO``: run a scenario's nodes as processes, watch sim time, record a bag.

Like ``ros2 launch``: every node is its own OS process started with ``--ros-args`` and a generated
``ros__parameters`` file; output is prefixed ``[node_name]``; on the scenario's duration (sim
time, read from ``/clock``), Ctrl-C or SIGTERM, the launcher sends SIGINT to every node, escalates
to SIGTERM and SIGKILL after timeouts and logs each step. The recorder (``rc2_bringup.recorder``)
is added when the run records, started first and stopped last so the bag holds everything.

Each run gets a fresh ``ROS_DOMAIN_ID`` (from a pool guarded by lock files, so parallel runs and
test workers never share one) unless ``ROS_DOMAIN_ID`` is set, and localhost-only discovery.
Exit status: 0 for a clean run (duration reached, every node stopped on SIGINT with status 0),
1 for a failed run (a required node exited, a node crashed, escalation was needed, wall timeout),
2 for an invalid scenario or command line (nothing started), 130/143 when interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import functools
import importlib
import math
import os
import random
import shutil
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import yaml

from rc2_bringup import procs
from rc2_bringup.bagcheck import TopicCount, check_lockstep
from rc2_bringup.scenario import (
    NodeSpec,
    Scenario,
    ScenarioError,
    apply_overrides,
    coerce_parameters,
    launch_parameters,
    load_scenario,
    module_exists,
    params_file_text,
)
from rc2_core.robots import RobotConfigError, load_robot_spec, urdf_joint_names
from rc2_core.timebase import final_step, final_time_s

T_START = time.monotonic()
PREFIX = "launch"
DOMAIN_POOL = (50, 100)  # inclusive; manual runs use lower ids
RECORDER_MODULE = "rc2_bringup.recorder"
PROGRESS_EVERY_WALL_S = 2.0
POLL_S = 0.02
GRAPH_GRACE_S = 20.0  # wall s: end at the duration even if some node was never discovered
STACK_DUMP_WAIT_S = 0.5  # wall s: for a node that ignored SIGINT to write its stacks before SIGTERM
RECORDER_COMPLETE_TIMEOUT_S = 15.0  # wall s: at most this long for the recorder to report the last steps
CAMERA_FRAME = "camera_optical"  # the frame_id of the simulator's camera/image_raw
RUN_DIR_PREFIX = "rc2-launch-"  # temporary run directories: rc2-launch-PID-XXXX


def remove_stale_run_dirs() -> None:
    """Remove the temporary directories of launchers that died without cleaning up (SIGKILL)."""
    for d in Path(tempfile.gettempdir()).glob(f"{RUN_DIR_PREFIX}*-*"):
        pid = d.name.removeprefix(RUN_DIR_PREFIX).split("-", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(d, ignore_errors=True)
        except PermissionError:
            pass


def resolve_topic(name: str, namespace: str, remaps: dict[str, str]) -> str:
    """Fully qualified name of a node's topic ``name`` in ``namespace``, after the node's remaps."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    full = name if name.startswith("/") else f"{ns}/{name}"
    for src, dst in remaps.items():
        src_full = src if src.startswith("/") else f"{ns}/{src}"
        if src_full == full:
            return dst if dst.startswith("/") else f"{ns}/{dst}"
    return full


def _is_mobile(robot: str) -> bool:
    try:
        return not robot.endswith(".urdf") and load_robot_spec(robot).base != "fixed"
    except (ValueError, RobotConfigError):
        return False


def check_record_dir(bag_dir: Path) -> None:
    """The bag directory must not exist and must be creatable; raises ScenarioError (nothing is created)."""
    if bag_dir.exists():
        if bag_dir.is_dir() and not any(bag_dir.iterdir()):
            return  # an empty directory is taken over
        raise ScenarioError(f"--record {bag_dir}: already exists; choose a new directory")
    parent = bag_dir.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ScenarioError(f"--record {bag_dir}: {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ScenarioError(f"--record {bag_dir}: cannot create it: {parent} is not writable")


@dataclass
class SimPlan:
    """A simulator of the run: its topics and last step, for the end of the run and the bag check."""

    name: str
    state_topic: str
    command_topic: str
    peer_topics: list[str]
    clock_topic: str
    rate_hz: float
    final_k: int
    lockstep: bool
    state_streams: list[str] = field(default_factory=list)  # published with every state (0..K), like it


def _state_streams(params: dict[str, Any], mobile: bool) -> list[str]:
    """The simulator's topics that carry one message with every state: ground truth of a mobile base, the
    F/T sensor's reading (relative names; docs/mobile.md, docs/interaction.md)."""
    out = ["ground_truth/odom"] if mobile else []
    if _nested_param(params, "ft_sensor.link", ""):
        out.append("ft_sensor/wrench")
    return out


@dataclass
class TfPlan:
    """What ``rc2 launch --record`` adds to the finished bag for Foxglove's 3-D panel (rc2_bringup.bag_tf)."""

    robot: str
    state_topic: str
    camera: tuple[str, list[float], list[float]] | None  # (parent link or "world", xyz, rpy) of the optical frame


def _nested_param(params: dict[str, Any], key: str, default: Any) -> Any:
    """``params["camera"]["link"]`` or ``params["camera.link"]``, whichever the scenario used."""
    if key in params:
        return params[key]
    node: Any = params
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def tf_plan(params: dict[str, Any], robot: str, state_topic: str) -> TfPlan | None:
    """The frames of one simulator's robot, or None for a mobile robot (its base pose is not in the joint states)."""
    if _is_mobile(robot):
        return None
    camera = None
    if _nested_param(params, "camera.enabled", False):  # defaults as rc2_sim.nodes.sim_node.CameraParams
        camera = (str(_nested_param(params, "camera.link", "")) or "world",
                  [float(v) for v in _nested_param(params, "camera.xyz", (0.0, -3.0, 0.0))],
                  [float(v) for v in _nested_param(params, "camera.rpy", (-math.pi / 2, 0.0, 0.0))])
    return TfPlan(robot=robot, state_topic=state_topic, camera=camera)


# --- ROS_DOMAIN_ID pool ---------------------------------------------------------------------------


def domain_lock_dir() -> Path:
    return Path(os.environ.get("RC2_DOMAIN_LOCK_DIR", Path(tempfile.gettempdir()) / "rc2-ros-domain-locks"))


def allocate_domain_id(pool: tuple[int, int] = DOMAIN_POOL) -> tuple[int, int]:
    """Lock a free ROS_DOMAIN_ID of ``pool``; returns (id, fd). The lock lives as long as the fd.

    Raises:
        RuntimeError: every id of the pool is in use.
    """
    d = domain_lock_dir()
    d.mkdir(parents=True, exist_ok=True)
    ids = list(range(pool[0], pool[1] + 1))
    random.shuffle(ids)
    for i in ids:
        fd = os.open(d / f"{i}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        return i, fd
    raise RuntimeError(f"no free ROS_DOMAIN_ID in {pool[0]}-{pool[1]} (locks in {d})")


# --- the watcher: /clock and the graph, from a tiny rclpy node in this process ---------------------


#: Fast DDS participant profile of the launcher's own monitor: it is created before the nodes, so its
#: start-up announcements reach nobody, and the nodes learnt of it only at its next periodic
#: announcement, 3 s later (seen in a third of the runs: the end of a 1 s run noticed 2.5 s late).
#: Announcing every 0.25 s for its whole life costs one small datagram per participant and period.
MONITOR_PROFILE_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="rc2_launch_monitor" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""
PROFILE_ENVS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


@contextlib.contextmanager
def monitor_profile(directory: Path) -> Iterator[None]:
    """While the monitor's participant is created: :data:`MONITOR_PROFILE_XML` as the default Fast DDS
    profile, unless the user set a profile file of their own (then theirs, untouched); the environment
    the nodes inherit is restored afterwards."""
    if any(os.environ.get(k) for k in PROFILE_ENVS):
        yield
        return
    path = directory / "monitor_fastdds.xml"
    path.write_text(MONITOR_PROFILE_XML)
    os.environ[PROFILE_ENVS[0]] = str(path)
    try:
        yield
    finally:
        os.environ.pop(PROFILE_ENVS[0], None)


class GraphMonitor:
    """Subscribes ``/clock`` and answers graph questions; spins in a background thread."""

    def __init__(self, clock_topics: list[str] | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock

        from rc2_core.rosutil import stamp_ns

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("_rc2_launch", context=self.context, start_parameter_services=False)
        self.clocks: dict[str, float] = {}  # latest time per clock topic [sim s]
        self.first_clock: tuple[float, float] | None = None  # (sim s, wall monotonic s) of the first /clock
        self._lock = threading.Lock()
        self.topics = list(clock_topics or ["/clock"])

        def on_clock(topic: str, msg: Any) -> None:
            with self._lock:
                self.clocks[topic] = stamp_ns(msg.clock) * 1e-9
                if self.first_clock is None and topic == self.topics[0]:
                    self.first_clock = (self.clocks[topic], time.monotonic())

        from diagnostic_msgs.msg import DiagnosticArray

        self.recorder_values: dict[str, str] = {}  # the recorder's latest /diagnostics key/values

        def on_diag(msg: Any) -> None:
            for st in msg.status:
                if st.name == "recorder":
                    with self._lock:
                        self.recorder_values = {kv.key: kv.value for kv in st.values}

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)  # matches any publisher
        self.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos)
        for topic in self.topics:
            self.node.create_subscription(Clock, topic, functools.partial(on_clock, topic), qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True, name="graph-monitor")
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except Exception:  # shutdown races end the thread quietly
            pass

    def recorder_stamps(self) -> dict[str, int]:
        """The recorder's latest header stamp per tracked topic [ns] (from its /diagnostics)."""
        with self._lock:
            return {k.removeprefix("last_stamp_ns "): int(v) for k, v in self.recorder_values.items()
                    if k.startswith("last_stamp_ns ") and v.lstrip("-").isdigit()}

    def sim_time_s(self) -> float | None:
        """The latest time of the slowest clock (None until every clock topic has been heard)."""
        with self._lock:
            if len(self.clocks) < len(self.topics):
                return None
            return min(self.clocks.values())

    def node_names(self) -> set[str]:
        try:
            pairs = self.node.get_node_names_and_namespaces()
        except Exception:
            return set()
        return {(ns.rstrip("/") + "/" + n) for n, ns in pairs}

    def count(self, topic: str, publishers: bool) -> int:
        try:
            return self.node.count_publishers(topic) if publishers else self.node.count_subscribers(topic)
        except Exception:
            return 0

    def close(self) -> None:
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
            self._rclpy.try_shutdown(context=self.context)  # type: ignore[attr-defined]
        except Exception:
            pass
        self._thread.join(2.0)


# --- the launcher ---------------------------------------------------------------------------------


@dataclass
class Managed:
    spec: NodeSpec
    argv: list[str]
    child: procs.Child | None = None
    retries: int = 0
    respawn_at: float | None = None
    finished: bool = False  # exited and will not be respawned
    is_recorder: bool = False
    exit_codes: list[int] = field(default_factory=list)
    pids: list[int] = field(default_factory=list)
    reported: int = -1  # pid whose exit has been logged


class Launcher:
    def __init__(self, scenario: Scenario, bag_dir: Path | None, sink: procs.OutputSink,
                 wall_timeout_s: float | None = None, cwd: str | None = None, add_tf: bool = True) -> None:
        self.sc = scenario
        self.bag_dir = bag_dir
        self.sink = sink
        self.cwd = cwd
        self.wall_timeout_s = wall_timeout_s if wall_timeout_s else scenario.effective_wall_timeout_s()
        self.failures: list[str] = []
        self.shutting_down = False
        self.interrupts: list[int] = []
        self.domain_fd: int | None = None
        remove_stale_run_dirs()
        self.tmpdir = Path(tempfile.mkdtemp(prefix=f"{RUN_DIR_PREFIX}{os.getpid()}-"))
        self.nodes: list[Managed] = []
        self.monitor: GraphMonitor | None = None
        self.sims: list[SimPlan] = []  # the lockstep simulators: what their bag topics must hold
        self.t_end: float | None = None  # sim time of the run's last step (None: no simulator, /clock >= duration)
        self.rtf = ""  # real-time factor text for the summary line
        self.counts: list[TopicCount] = []
        self.tf: TfPlan | None = None  # the robot whose frames the finished bag gets
        self.add_tf = add_tf

    def log(self, text: str) -> None:
        self.sink.line(PREFIX, text)

    # -- preparation (no process yet) --

    def prepare(self) -> None:
        """Check everything that can be checked and write the parameter files; raises ScenarioError.

        Nothing is started and nothing is created outside the run's temporary directory: a scenario that
        fails here leaves no empty bag directory behind.
        """
        records = self.bag_dir is not None and self.sc.record is not None
        if records and not module_exists(RECORDER_MODULE):
            raise ScenarioError(f"{self.sc.path}: key 'record': recorder module {RECORDER_MODULE} not found "
                                "(run with --no-record)")
        if self.bag_dir is not None:
            check_record_dir(self.bag_dir)
        specs = list(self.sc.nodes)
        names = [s.fq_name for s in specs]
        if "/recorder" in names and records:
            raise ScenarioError(f"{self.sc.path}: key 'nodes': a node is named 'recorder', which the launcher adds")
        (self.tmpdir / "params").mkdir()
        plans: dict[str, dict[str, Any]] = {}
        robots: dict[str, tuple[str, str]] = {}  # namespace -> (node, robot) of the first node there
        for i, spec in enumerate(specs):
            warnings: list[str] = []
            params = coerce_parameters(spec, self.sc.path, warnings=warnings)
            for w in warnings:
                self.log(f"warning: {w}")
            params = launch_parameters(self.sc, NodeSpec(**{**spec.__dict__, "parameters": params}), 0)
            self._validate_node(i, spec, params, robots)
            plans[spec.fq_name] = params
        # the simulators: named participants, the last step, one /clock
        for spec in specs:
            if spec.module != "sim":
                continue
            params = plans[spec.fq_name]
            ns = spec.namespace.strip("/")
            state_topic = resolve_topic("joint_states", ns, spec.remaps)
            waiters = [n.fq_name for n in specs if n.joint_states_subscriber and n.module != "sim"
                       and n.namespace.strip("/") == ns]
            if records and self.sc.records_topic(state_topic):
                waiters.insert(0, "/recorder")
            if "expected_nodes" not in spec.parameters:
                params["expected_nodes"] = waiters
            if "expected_subscribers" not in spec.parameters:
                params["expected_subscribers"] = len(params["expected_nodes"])
            rate = float(params.get("rate_hz", 1000.0))
            if self.sims:  # one /clock per graph: a further simulator keeps its clock in its namespace
                params.setdefault("clock_topic", "clock")
            params["max_time_s"] = final_time_s(float(params["max_time_s"]), rate)
            clock = str(params.get("clock_topic", "/clock"))
            mobile = _is_mobile(str(params.get("robot", self.sc.robot)))
            self.sims.append(SimPlan(
                name=spec.fq_name, state_topic=state_topic,
                command_topic=resolve_topic("cmd_vel" if mobile else "joint_commands", ns, spec.remaps),
                peer_topics=[resolve_topic(t, ns, spec.remaps) for t in params.get("lockstep_peers", [])],
                clock_topic=clock if clock.startswith("/") else resolve_topic(clock, ns, {}),
                rate_hz=rate, final_k=final_step(float(params["max_time_s"]), rate),
                lockstep=bool(params.get("lockstep", True)),
                state_streams=[resolve_topic(t, ns, spec.remaps) for t in _state_streams(params, mobile)]))
            if records and self.tf is None and not ns and self.sc.records_topic(state_topic):
                self.tf = tf_plan(params, str(params.get("robot", self.sc.robot)), state_topic)
        if self.sims:
            self.t_end = max(sp.final_k / sp.rate_hz for sp in self.sims)
        if records:
            assert self.bag_dir is not None
            rec_params: dict[str, Any] = {"output": str(self.bag_dir), "storage": self.sc.storage}
            if self.sc.record:
                rec_params["topics"] = list(self.sc.record)
            last = [sp.state_topic for sp in self.sims if self.sc.records_topic(sp.state_topic)]
            if last:
                rec_params["subscribe_last"] = last
            if self.t_end is not None:
                rec_params["final_stamp_s"] = self.t_end
            tracked = [t for sp in self.sims if sp.lockstep for t in (sp.command_topic, *sp.peer_topics)
                       if self.sc.records_topic(t)]
            if tracked:
                rec_params["track_topics"] = tracked
            specs.insert(0, NodeSpec(module="recorder", name="recorder", parameters=rec_params))
            plans["/recorder"] = rec_params
        for spec in specs:
            params = {**plans[spec.fq_name], "use_sim_time": True}  # logs and timers follow /clock
            if spec.module == "recorder":
                params.pop("use_sim_time")  # its flush and discovery timers are wall timers
            pfile = self.tmpdir / "params" / f"{spec.fq_name.strip('/').replace('/', '__')}.yaml"
            pfile.write_text(params_file_text("/**", params))
            argv = [sys.executable, "-m", "rc2_bringup.procs", spec.python_module, "--ros-args",
                    "-r", f"__node:={spec.name}"]
            if spec.namespace.strip("/"):
                argv += ["-r", f"__ns:=/{spec.namespace.strip('/')}"]
            argv += ["--params-file", str(pfile)]
            for src, dst in spec.remaps.items():
                argv += ["-r", f"{src}:={dst}"]
            self.nodes.append(Managed(spec=spec, argv=argv, is_recorder=spec.module == "recorder"))
        (self.tmpdir / "scenario.yaml").write_text(yaml.safe_dump(_scenario_dump(self.sc), sort_keys=False))

    def _validate_node(self, i: int, spec: NodeSpec, params: dict[str, Any],
                       robots: dict[str, tuple[str, str]]) -> None:
        """What a node would only find once started: a module without main, another robot, wrong lengths."""
        where = f"{self.sc.path}: key 'nodes[{i}]"
        try:
            mod = importlib.import_module(spec.python_module)
        except Exception as exc:
            raise ScenarioError(f"{where}.module': cannot import {spec.python_module}: {exc}") from None
        if not callable(getattr(mod, "main", None)):
            raise ScenarioError(f"{where}.module': module {spec.python_module} has no main(argv)")
        robot = str(params.get("robot", self.sc.robot))
        try:
            rspec = load_robot_spec(robot) if not robot.endswith(".urdf") else None
            joints = urdf_joint_names(rspec.urdf_path if rspec else robot)
        except (ValueError, RobotConfigError) as exc:
            raise ScenarioError(f"{where}.parameters.robot': {exc}") from None
        # the simulated robot may differ from the believed one (a payload, a mass error), but a node that
        # names other joints than its neighbours would reject every message of theirs
        ns = spec.namespace.strip("/")
        if ns in robots and robots[ns][1] != ",".join(joints):
            other, theirs = robots[ns]
            raise ScenarioError(f"{where}.parameters.robot': '{spec.name}' runs robot {robot!r} with joints {joints}, "
                                f"but '{other}' in the same namespace has joints [{theirs}]: set the robot once, "
                                "with the scenario's 'robot' key (or give each robot its own namespace)")
        robots.setdefault(ns, (spec.name, ",".join(joints)))
        validate = getattr(mod, "validate_parameters", None)
        if not callable(validate):
            return
        try:
            validate(params, joints)
        except (ValueError, TypeError, RobotConfigError) as exc:
            raise ScenarioError(f"{where}.parameters' ({spec.name}): {exc}") from None

    def _env(self, domain_id: int, recorder: bool) -> dict[str, str]:
        env = dict(os.environ)
        env.update({
            "ROS_DOMAIN_ID": str(domain_id),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "PYTHONUNBUFFERED": "1",
            "RCUTILS_COLORIZED_OUTPUT": "0",
            procs.PARENT_PID_ENV: str(os.getpid()),
            # the recorder closes its bag on SIGTERM; every other node dies outright with the launcher
            procs.DEATH_SIGNAL_ENV: "SIGTERM" if recorder else "SIGKILL",
        })
        env.pop("ROS_LOCALHOST_ONLY", None)
        return env

    # -- running --

    def _on_signal(self, signum: int, _frame: Any) -> None:
        self.interrupts.append(signum)

    def _start(self, m: Managed) -> None:
        m.child = procs.Child(m.spec.name, m.argv, self._env(self.domain_id, m.is_recorder), self.sink, cwd=self.cwd)
        pid = m.child.start()
        m.pids.append(pid)
        self.log(f"started {m.spec.name} (pid {pid}): {m.spec.python_module}"
                 + (f" [respawn {m.retries}]" if m.retries else ""))

    def run(self) -> int:
        env_domain = os.environ.get("ROS_DOMAIN_ID")
        if env_domain:
            self.domain_id = int(env_domain)
        elif self.sc.domain_id is not None:
            self.domain_id = self.sc.domain_id
        else:
            self.domain_id, self.domain_fd = allocate_domain_id()
        os.environ["ROS_DOMAIN_ID"] = str(self.domain_id)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        if self.bag_dir is not None and self.sc.record is not None:
            self.bag_dir.parent.mkdir(parents=True, exist_ok=True)
        try:
            return self._run()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            if self.monitor is not None:
                self.monitor.close()
            if self.domain_fd is not None:
                os.close(self.domain_fd)
            self._save_run_files()
            shutil.rmtree(self.tmpdir, ignore_errors=True)

    def _run(self) -> int:
        sc = self.sc
        self.log(f"scenario {sc.path}: robot {sc.robot}, duration {sc.duration:g} s, "
                 f"ROS_DOMAIN_ID={self.domain_id}, {len(self.nodes)} processes"
                 + (f", recording to {self.bag_dir}" if self.bag_dir is not None and sc.record is not None else ""))
        try:  # first, so that its discovery runs while the nodes start
            with monitor_profile(self.tmpdir):
                self.monitor = GraphMonitor([sp.clock_topic for sp in self.sims] or ["/clock"])
        except Exception as exc:
            self.failures.append(f"cannot start the launch monitor: {exc}")
            self.log(f"error: cannot start the launch monitor: {exc}")
            return self._shutdown(1)
        for m in self.nodes:
            self._start(m)

        graph_ready = False
        last_progress = time.monotonic()
        t_run = time.monotonic()
        reason = ""
        while True:
            now = time.monotonic()
            if self.interrupts:
                sig = self.interrupts[0]
                reason = f"received {procs.signal_name(sig)}"
                self.log(f"{reason}: shutting down")
                return self._shutdown(128 + sig)
            for m in self.nodes:
                self._check_exit(m, now)
            if self.shutting_down:  # a required node exited
                return self._shutdown(1)
            for m in self.nodes:
                if m.respawn_at is not None and now >= m.respawn_at:
                    m.respawn_at = None
                    self._start(m)
            if all(m.finished for m in self.nodes if not m.is_recorder):
                self.failures.append("every node exited before the duration was reached")
                self.log("every node exited before the duration was reached")
                return self._shutdown(1)
            t_sim = self.monitor.sim_time_s()
            if not graph_ready:
                graph_ready, what = self._graph_ready(t_sim)
                if graph_ready:
                    self.log(f"graph ready after {now - T_START:.2f} s: {what}")
            # the run ends at the duration once the graph has been seen ready (a clock may outrun
            # the discovery of the other nodes), or after GRAPH_GRACE_S without it
            end = sc.duration - 1e-9 if self.t_end is None else self.t_end - 1e-6  # the last step (timebase)
            if t_sim is not None and t_sim >= end and (graph_ready or now - t_run > GRAPH_GRACE_S):
                if not graph_ready:
                    self.log("warning: duration reached before every node was discovered")
                self._note_rtf(t_sim, now)
                self.log(f"duration reached: sim time {t_sim:.3f} s after {now - t_run:.2f} s wall, {self.rtf}")
                self._wait_recorder_complete()
                return self._shutdown(0)
            if now - last_progress >= PROGRESS_EVERY_WALL_S:
                last_progress = now
                shown = "no /clock yet" if t_sim is None else f"{t_sim:.2f} / {sc.duration:g} s"
                self.log(f"sim time {shown} (wall {now - t_run:.1f} s)")
            if now - t_run > self.wall_timeout_s:
                shown = "no /clock received" if t_sim is None else f"sim time {t_sim:.3f} s"
                self.failures.append(f"wall timeout {self.wall_timeout_s:g} s ({shown})")
                self.log(f"error: wall timeout after {self.wall_timeout_s:g} s, {shown} of {sc.duration:g} s")
                return self._shutdown(1)
            time.sleep(POLL_S)

    def _wait_recorder_complete(self, timeout_s: float = RECORDER_COMPLETE_TIMEOUT_S) -> None:
        """Before any node stops: wait until the recorder has received the last step of every lockstep topic.

        A publisher that exits takes its unacknowledged samples with it, so the nodes are stopped only once
        the recorder reports (in its /diagnostics) the last state and the last answers; bounded, and what
        is still missing then is found by the bag check.
        """
        if self.monitor is None or self.bag_dir is None or self.sc.record is None:
            return
        from rc2_core.timebase import step_ns

        want: dict[str, int] = {}
        for sp in self.sims:
            if not sp.lockstep:
                continue
            if self.sc.records_topic(sp.state_topic):
                want[sp.state_topic] = step_ns(sp.final_k, sp.rate_hz)
            for t in (sp.command_topic, *sp.peer_topics):
                if self.sc.records_topic(t):
                    want[t] = step_ns(max(sp.final_k - 1, 0), sp.rate_hz)
        if not want:
            return
        deadline = time.monotonic() + timeout_s
        said = False
        while time.monotonic() < deadline and not self.interrupts:
            got = self.monitor.recorder_stamps()
            late = [t for t, ns in want.items() if got.get(t, -1) < ns]
            if not late:
                return
            if not said and time.monotonic() > deadline - timeout_s + 1.0:
                self.log(f"waiting for the recorder to receive the last steps of {', '.join(late)}")
                said = True
            time.sleep(POLL_S)
        self.log("warning: the recorder did not report the last steps in time; the bag check will tell")

    def _note_rtf(self, t_sim: float | None, now: float) -> None:
        first = self.monitor.first_clock if self.monitor is not None else None
        if t_sim is None or first is None or now <= first[1] or t_sim <= first[0]:
            self.rtf = "real-time factor n/a (no /clock progress)"
        else:
            self.rtf = f"real-time factor {(t_sim - first[0]) / (now - first[1]):.3f}"

    def _graph_ready(self, t_sim: float | None) -> tuple[bool, str]:
        """Every simulator stepping (each publishes its clock only once its named participants are matched),
        or, with no simulator, every node discovered."""
        assert self.monitor is not None
        expected = {m.spec.fq_name for m in self.nodes if not m.finished}
        n_seen = len(expected & self.monitor.node_names())
        if self.sims:
            if t_sim is None:
                return False, ""
            return True, (f"{len(self.sims)} simulator{'s' if len(self.sims) > 1 else ''} stepping (sim time "
                          f"{t_sim:.3f} s), {n_seen}/{len(expected)} nodes discovered")
        if n_seen < len(expected):
            return False, ""
        return True, f"{len(expected)} nodes discovered"

    def _check_exit(self, m: Managed, now: float) -> None:
        if m.child is None or m.finished or m.respawn_at is not None:
            return
        code = m.child.poll()
        if code is None:
            return
        m.reported = m.child.pid
        m.child.join_output(1.0)
        m.exit_codes.append(code)
        self.log(f"process {m.spec.name} (pid {m.child.pid}) exited: {procs.describe_status(code)}")
        if m.spec.required or m.is_recorder:
            what = "required node" if m.spec.required else "the recorder"
            self.failures.append(f"{what} '{m.spec.name}' exited ({procs.describe_status(code)})")
            self.log(f"{what} '{m.spec.name}' exited: shutting everything down")
            m.finished = True
            self.shutting_down = True
            return
        if code != 0:
            self.failures.append(f"node '{m.spec.name}' exited with {procs.describe_status(code)}")
        if m.spec.respawn and (m.spec.respawn_max_retries < 0 or m.retries < m.spec.respawn_max_retries):
            m.retries += 1
            m.respawn_at = now + m.spec.respawn_delay
            limit = "unlimited" if m.spec.respawn_max_retries < 0 else str(m.spec.respawn_max_retries)
            self.log(f"respawning {m.spec.name} in {m.spec.respawn_delay:g} s (retry {m.retries}/{limit})")
        else:
            if m.spec.respawn:
                self.log(f"{m.spec.name}: respawn retries exhausted ({m.spec.respawn_max_retries})")
            m.finished = True

    # -- stopping --

    def _stop_group(self, group: list[Managed]) -> list[str]:
        """SIGINT -> SIGTERM -> SIGKILL for the running children of ``group``; names of those escalated."""
        children = [m.child for m in group if m.child is not None and m.child.running()]
        escalated: list[str] = []
        if not children:
            return escalated
        steps = ((signal.SIGINT, self.sc.sigint_timeout_s), (signal.SIGTERM, self.sc.sigterm_timeout_s),
                 (signal.SIGKILL, 5.0))
        for sig, timeout in steps:
            alive = [c for c in children if c.running()]
            if not alive:
                break
            if sig != signal.SIGINT:
                if sig == signal.SIGTERM:  # where a node that ignored SIGINT is stuck, for its log
                    asked = [c for c in alive if c.dump_stacks()]
                    if asked:
                        self.log(f"{', '.join(c.name for c in asked)} did not stop on SIGINT: its Python stacks follow")
                        procs.wait_all(asked, STACK_DUMP_WAIT_S)
                    alive = [c for c in alive if c.running()]
                    if not alive:
                        break
                escalated += [c.name for c in alive if c.name not in escalated]
                self.log(f"{', '.join(c.name for c in alive)} still running: escalating to {procs.signal_name(sig)}")
            else:
                self.log(f"sending SIGINT to {', '.join(c.name for c in alive)}")
            for c in alive:
                c.signal(sig)
            n0 = len(self.interrupts)  # a further Ctrl-C / SIGTERM skips the rest of this wait

            def hurry(n0: int = n0) -> bool:
                return len(self.interrupts) > n0

            procs.wait_all(alive, timeout, stop_early=hurry if sig != signal.SIGKILL else None)
        for c in children:
            c.join_output(2.0)
            if c.kill_group_leftovers():
                self.log(f"killed processes left in {c.name}'s process group (SIGKILL)")
        return escalated

    def _shutdown(self, status: int) -> int:
        self.shutting_down = True
        for m in self.nodes:
            m.respawn_at = None  # never respawn while shutting down
        self.log("shutting down")
        groups = ([m for m in self.nodes if not m.is_recorder], [m for m in self.nodes if m.is_recorder])
        for group in groups:
            escalated = self._stop_group(group)
            if escalated:
                self.failures.append(f"{', '.join(escalated)} did not stop on SIGINT")
        for m in self.nodes:
            code = m.child.poll() if m.child is not None else None
            if m.child is None or code is None or m.reported == m.child.pid:
                continue
            m.reported = m.child.pid
            m.exit_codes.append(code)
            self.log(f"process {m.spec.name} (pid {m.child.pid}) exited: {procs.describe_status(code)}")
            if code not in (0, -signal.SIGINT, 130):
                self.failures.append(f"node '{m.spec.name}' stopped with {procs.describe_status(code)}")
        counts = ""
        if self.bag_dir is not None and self.sc.record is not None:
            if (self.bag_dir / "metadata.yaml").is_file():
                counts = self._check_bag(completed=status == 0)
                self.log(f"bag: {self.bag_dir}" + (f": {counts}" if counts else ""))
                if status == 0 and not self.failures:
                    self._add_tf()
                elif self.tf is not None and self.add_tf:
                    self.log(f"no frames added to the bag of a run that did not end cleanly "
                             f"(rc2 bag add-tf {self.bag_dir} --robot {self.tf.robot} adds them)")
            elif self.bag_dir.exists():
                self.failures.append(f"bag {self.bag_dir} was not finalised (no metadata.yaml; "
                                     f"try rc2 bag reindex {self.bag_dir})")
            else:
                self.log("no bag was created")
        if status == 0 and self.failures:
            status = 1
        if not self.rtf:
            self._note_rtf(self.monitor.sim_time_s() if self.monitor is not None else None, time.monotonic())
        if status == 0:
            self.log(f"clean run: exit status 0, {self.rtf}")
        else:
            self.log(f"run failed: exit status {status}, {self.rtf}"
                     + (": " + "; ".join(self.failures) if self.failures else ""))
        return status

    def _check_bag(self, completed: bool) -> str:
        """Per-topic step counts of the bag against what a lockstep run must hold; a shortfall fails the run."""
        from rc2_bringup.bagio import BagError, open_bag

        assert self.bag_dir is not None
        parts: list[str] = []
        try:
            with open_bag(self.bag_dir) as bag:
                for sp in self.sims:
                    if not sp.lockstep or not self.sc.records_topic(sp.state_topic):
                        continue
                    answers = [t for t in (sp.command_topic, *sp.peer_topics) if self.sc.records_topic(t)]
                    k = sp.final_k
                    if not completed:  # an interrupted run: count up to the last state it reached
                        try:
                            k = max(0, len(bag.joint_states(sp.state_topic).t) - 1)
                        except BagError:
                            k = 0
                    streams = [t for t in sp.state_streams if self.sc.records_topic(t)]
                    for c in check_lockstep(bag, sp.state_topic, answers, k, sp.rate_hz, streams):
                        self.counts.append(c)
                        parts.append(c.line())
                        if completed and not c.complete:
                            self.failures.append(f"bag {self.bag_dir} misses {c.expected - c.got} steps of "
                                                 f"{c.topic} (first at t = {c.first_missing_s:.6f} s)")
                others = [f"{t} {n}" for t, (_ty, n) in sorted(bag.topics.items())
                          if t not in {c.topic for c in self.counts}]
                if others:
                    parts.append("messages: " + ", ".join(others))
        except BagError as exc:
            self.failures.append(f"bag {self.bag_dir} cannot be read: {exc}")
        return "; ".join(parts)

    def _add_tf(self) -> None:
        """Give the finished bag of a clean run /tf, /tf_static and /robot_description (rc2_bringup.bag_tf),
        so that it opens in Foxglove with the robot in 3-D. The bag stays as it was if that fails (a warning)."""
        if not self.add_tf or self.tf is None or self.bag_dir is None:
            return
        from rc2_bringup.bag_tf import NEW_TOPICS, add_tf
        from rc2_bringup.bagio import open_bag

        t0 = time.monotonic()
        try:
            with open_bag(self.bag_dir) as bag:
                present = [t for t in NEW_TOPICS if t in bag.topics]
                if present or self.tf.state_topic not in bag.topics:
                    self.log(f"no frames added: the bag {'has ' + ', '.join(present) if present else 'lacks '}"
                             f"{'' if present else self.tf.state_topic}")
                    return
            frames = []
            if self.tf.camera is not None:
                import numpy as np

                from rc2_sim.camera import pose_matrix

                parent, xyz, rpy = self.tf.camera
                frames.append((parent, CAMERA_FRAME, pose_matrix(np.asarray(xyz), np.asarray(rpy))))
            add_tf(self.bag_dir, self.tf.robot, joint_states=self.tf.state_topic, static_frames=frames)
        except Exception as exc:  # the bag as recorded stays valid whatever went wrong here
            self.log(f"warning: could not add /tf, /tf_static, /robot_description to the bag: {exc}")
            return
        self.log(f"bag: added /tf, /tf_static, /robot_description ({self.tf.robot} from {self.tf.state_topic}, "
                 f"{time.monotonic() - t0:.2f} s)")

    def _save_run_files(self) -> None:
        """Keep the resolved scenario and the parameter files beside the bag (``BAG/launch/``)."""
        if self.bag_dir is None or not self.bag_dir.is_dir():
            return
        dest = self.bag_dir / "launch"
        try:
            shutil.copytree(self.tmpdir, dest, dirs_exist_ok=True)
            pids = {m.spec.name: m.pids for m in self.nodes}
            (dest / "pids.yaml").write_text(yaml.safe_dump(pids))
            # what the bag must hold, for `rc2 bag info` (rc2_bringup.bagcheck.expected_steps)
            expected = [{"state_topic": sp.state_topic, "rate_hz": sp.rate_hz, "final_k": sp.final_k,
                         "answer_topics": [t for t in (sp.command_topic, *sp.peer_topics)
                                           if self.sc.records_topic(t)],
                         "state_streams": [t for t in sp.state_streams if self.sc.records_topic(t)]}
                        for sp in self.sims if sp.lockstep and self.sc.records_topic(sp.state_topic)]
            (dest / "expected_steps.yaml").write_text(yaml.safe_dump(expected, sort_keys=False))
        except OSError as exc:
            self.log(f"warning: could not save the run files in {dest}: {exc}")


def _scenario_dump(sc: Scenario) -> dict[str, Any]:
    return {
        "description": sc.description, "robot": sc.robot, "duration": sc.duration,
        "record": "none" if sc.record is None else ("all" if not sc.record else list(sc.record)),
        "storage": sc.storage,
        "nodes": [{"module": n.module, "name": n.name, "namespace": n.namespace, "parameters": n.parameters,
                   "remaps": n.remaps, "required": n.required, "respawn": n.respawn} for n in sc.nodes],
    }


def default_record_dir(sc: Scenario) -> Path:
    return Path("out") / "runs" / f"{sc.name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rc2 launch", description="Run a scenario: every node a process, lockstep, bag.")
    ap.add_argument("scenario", help="scenario YAML path or name in config/scenarios")
    ap.add_argument("--duration", type=float, default=None, help="override the duration [sim s]")
    ap.add_argument("--record", metavar="DIR", default=None,
                    help="bag directory (must not exist; default out/runs/SCENARIO-TIME)")
    ap.add_argument("--no-record", action="store_true", help="do not record a bag")
    ap.add_argument("--view", action="store_true",
                    help="add the live viewer node (as the scenario key 'view: true'; rc2 view --help)")
    ap.add_argument("--no-tf", action="store_true",
                    help="do not add /tf, /tf_static, /robot_description to the finished bag")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NODE.PARAM=VALUE",
                    help="override a node parameter (value parsed as YAML); repeatable")
    ap.add_argument("--wall-timeout", type=float, default=None, metavar="S",
                    help="abort after S wall seconds (default from the scenario, or 60 + 8 x duration)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    sink = procs.OutputSink()
    try:
        sc = load_scenario(args.scenario)
        if args.view and not any(n.fq_name == "/viewer" for n in sc.nodes):
            sc.nodes.append(NodeSpec(module="viewer", name="viewer", joint_states_subscriber=True))
        sc = apply_overrides(sc, args.sets, args.duration)
        bag_dir: Path | None = None
        if args.record and sc.record is None:
            sink.line(PREFIX, f"note: {sc.path} records nothing (record: none): --record {args.record} ignored")
        if not args.no_record and sc.record is not None:
            bag_dir = Path(args.record) if args.record else default_record_dir(sc)
            bag_dir = bag_dir.absolute()  # created by the run, once every check has passed
        launcher = Launcher(sc, bag_dir, sink, wall_timeout_s=args.wall_timeout, add_tf=not args.no_tf)
    except ScenarioError as exc:
        sys.stderr.write(f"rc2 launch: error: {exc}\n")
        return 2
    domain = os.environ.get("ROS_DOMAIN_ID", "")
    if domain and not (domain.isdigit() and 0 <= int(domain) <= 232):
        shutil.rmtree(launcher.tmpdir, ignore_errors=True)
        sys.stderr.write(f"rc2 launch: error: ROS_DOMAIN_ID={domain!r} is not an integer in [0, 232]\n")
        return 2
    try:
        launcher.prepare()
    except ScenarioError as exc:
        shutil.rmtree(launcher.tmpdir, ignore_errors=True)
        sys.stderr.write(f"rc2 launch: error: {exc}\n")
        return 2
    return launcher.run()


if __name__ == "__main__":
    from rc2_core.fastexit import exit_process

    exit_process(main())
