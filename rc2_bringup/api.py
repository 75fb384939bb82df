"""A Python API for experiments: run a scenario, get its exit status and its bag as NumPy arrays.

Example (executed by tests/integration/test_api.py)::

    from rc2_bringup.api import launch

    run = launch("planar_2r_pid", set={"controller.gains.kp": [200.0, 200.0]}, duration=1.0,
                 record="out/pid")
    assert run.ok, run.output
    js = run.bag["/joint_states"]
    q = js.position            # (N, 2) [rad], one row per message, columns in js.names order
    t = js.t                   # (N,) header stamps [s]
    err = run.bag["controller/reference"].field("position")  # any numeric field, (N, k)

Each run is ``python -m rc2_bringup.cli launch SCENARIO ...`` in a child process: it allocates
its own ROS domain, so runs in parallel never hear each other (``rc2 sweep`` is built on this).
The bag is read with :mod:`rc2_bringup.bagio`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rc2_bringup.bagio import JOINT_STATE_TYPE, Bag, open_bag

ROOT = Path(__file__).resolve().parents[1]


def set_args(overrides: Mapping[str, Any] | None) -> list[str]:
    """``{"controller.gains.kp": [1.0, 2.0]}`` -> ``["--set", "controller.gains.kp=[1.0, 2.0]"]`` (YAML values)."""
    out: list[str] = []
    for key, value in (overrides or {}).items():
        if isinstance(value, tuple | np.ndarray):
            value = list(np.asarray(value).tolist())
        out += ["--set", f"{key}={json.dumps(value)}"]
    return out


class TopicReader:
    """One topic of a bag as arrays: ``reader.position`` / ``reader.field("pose.position.x")``.

    For a JointState topic the attributes are those of :class:`rc2_bringup.bagio.JointStates`
    (``t``, ``stamp_ns``, ``t_receive``, ``position``, ``velocity``, ``effort``, ``names``). For any
    other topic an attribute is a field path (``reader.wrench`` is ``field("wrench")``), ``t`` the
    header stamps (or receive time since the bag's start without a header).
    """

    def __init__(self, bag: Bag, topic: str) -> None:
        self._bag = bag
        self.topic = topic
        self.msgtype = bag.msgtype(topic)
        self._js = bag.joint_states(topic) if self.msgtype == JOINT_STATE_TYPE else None

    def __len__(self) -> int:
        return self._bag.topics[self._bag._check_topic(self.topic)][1]

    def field(self, path: str) -> np.ndarray:
        """(N, k) values of a numeric field path (k = 1 squeezed to (N,))."""
        values = self._bag.series(self.topic, path).values
        return values[:, 0] if values.ndim == 2 and values.shape[1] == 1 else values

    def dataframe(self, fields: list[str] | None = None, x: str = "auto") -> Any:
        """The topic as a pandas DataFrame: one row per message, one column per number.

        Columns are the labels of :meth:`rc2_bringup.bagio.Bag.series` (``position[joint1]``,
        ``pose.position.x``, ``position[0]``); the index ``t`` is the header stamp [s] (or, without a
        header or with ``x="receive"``, the receive time since the bag's start). ``fields``: field
        paths (default: ``position``, ``velocity``, ``effort`` of a JointState; every numeric
        top-level field but the header otherwise). Built from the NumPy arrays of this reader.
        """
        import pandas as pd

        bag, topic = self._bag, self.topic
        if fields is None:
            fields = ["position", "velocity", "effort"] if self._js is not None else _numeric_fields(bag, topic)
        columns: dict[str, np.ndarray] = {}
        t: np.ndarray | None = None
        for path in fields:
            ser = bag.series(topic, path, x=x)
            t = ser.t if t is None else t
            for j, label in enumerate(ser.labels):
                columns[label] = ser.values[:, j]
        index = pd.Index(t if t is not None else np.zeros(0), name="t")
        return pd.DataFrame(columns, index=index)

    @property
    def t(self) -> np.ndarray:
        if self._js is not None:
            return self._js.t
        return self._bag.series(self.topic, _first_numeric_field(self._bag, self.topic)).t

    @property
    def messages(self) -> list[tuple[int, Any]]:
        """``[(receive ns, message), ...]`` decoded (rosbags dataclasses)."""
        return self._bag.messages(self.topic)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if self._js is not None and hasattr(self._js, name):
            return getattr(self._js, name)
        return self.field(name)


def _numeric_fields(bag: Bag, topic: str) -> list[str]:
    """The top-level fields of a topic's messages that flatten to numbers (the header left out)."""
    from rc2_bringup.bagio import BagError

    msgs = bag.messages(topic)
    if not msgs:
        return []
    out = []
    for name in msgs[0][1].__dataclass_fields__:
        if name.startswith("_") or name == "header":
            continue
        try:
            bag.series(topic, name)
        except BagError:
            continue  # strings, empty arrays of messages
        out.append(str(name))
    return out


def _first_numeric_field(bag: Bag, topic: str) -> str:
    msgs = bag.messages(topic)
    if msgs and hasattr(msgs[0][1], "header"):
        return "header.stamp.sec"
    for name in msgs[0][1].__dataclass_fields__ if msgs else ():
        if not name.startswith("_"):
            return str(name)
    raise AttributeError(f"{topic}: no fields")


class BagView:
    """``bag["/joint_states"]`` -> :class:`TopicReader`; ``bag.topics``; the open :class:`Bag` as ``.raw``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.raw = open_bag(path)

    def __getitem__(self, topic: str) -> TopicReader:
        return TopicReader(self.raw, topic)

    @property
    def topics(self) -> dict[str, tuple[str, int]]:
        return self.raw.topics

    def close(self) -> None:
        self.raw.close()


@dataclass
class Run:
    """The result of :func:`launch`."""

    scenario: str
    returncode: int
    output: str
    bag_dir: Path | None
    wall_s: float
    _bag: BagView | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.returncode == 0

    @property
    def bag(self) -> BagView:
        """The run's bag (opened on first use)."""
        if self._bag is None:
            if self.bag_dir is None or not self.bag_dir.exists():
                raise FileNotFoundError(f"{self.scenario}: no bag (exit {self.returncode})\n{self.output[-2000:]}")
            self._bag = BagView(self.bag_dir)
        return self._bag

    def close(self) -> None:
        if self._bag is not None:
            self._bag.close()

    def __enter__(self) -> Run:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _default_signals() -> None:
    """In the child: SIGINT and SIGTERM handled by default and not blocked. A caller that ignores
    or blocks them (a Ray worker thread, a background job) would otherwise pass that down to every
    node (dispositions SIG_IGN and the signal mask survive exec), and the launcher's SIGINT could
    not stop them."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def launch(scenario: str | os.PathLike[str], set: Mapping[str, Any] | None = None,
           duration: float | None = None, record: str | os.PathLike[str] | bool | None = True,
           wall_timeout: float | None = None, env: Mapping[str, str] | None = None,
           args: list[str] | None = None) -> Run:
    """Run ``scenario`` (a name in config/scenarios or a YAML path) to its end.

    Args:
        scenario: scenario name or path.
        set: parameter overrides ``{"node.param": value}`` (``rc2 launch --set``).
        duration: override of the duration [sim s].
        record: bag directory (must not exist); True: a new temporary directory; False/None: no bag.
        wall_timeout: abort after this many wall seconds (default: the launcher's).
        env: extra environment for the run.
        args: further ``rc2 launch`` arguments.

    Returns:
        The :class:`Run` (its ``returncode`` is ``rc2 launch``'s: 0 a clean run).
    """
    argv = [sys.executable, "-m", "rc2_bringup.cli", "launch", str(scenario)]
    bag_dir: Path | None = None
    if record is True:
        bag_dir = Path(tempfile.mkdtemp(prefix="rc2-run-")) / "bag"
    elif record:
        bag_dir = Path(record).absolute()
    argv += ["--record", str(bag_dir)] if bag_dir is not None else ["--no-record"]
    if duration is not None:
        argv += ["--duration", repr(float(duration))]
    if wall_timeout is not None:
        argv += ["--wall-timeout", repr(float(wall_timeout))]
    argv += set_args(set) + list(args or [])
    full_env = dict(os.environ)
    full_env.pop("ROS_DOMAIN_ID", None)  # the launcher allocates a free one
    full_env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    full_env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [full_env.get("PYTHONPATH")])])
    full_env.update(env or {})
    t0 = time.monotonic()
    proc = subprocess.run(argv, env=full_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          check=False, preexec_fn=_default_signals)
    return Run(str(scenario), proc.returncode, proc.stdout, bag_dir, time.monotonic() - t0)
