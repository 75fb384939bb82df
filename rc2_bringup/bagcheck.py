"""Does a lockstep bag hold every step? Per-topic counts of a run's bag against what it must hold.

A lockstep run of final step K holds states 0..K on the simulator's state topic and, for every state
the simulator waited on (0..K-1), one answer on the command topic and on each lockstep peer topic; the
simulator's other per-state streams (a mobile base's ground truth, an F/T reading), when recorded, hold
states 0..K too.
Repetitions (a state asked for again, its answer given again) count once: what matters is which steps
are there. :func:`check_lockstep` says which are missing; ``rc2 launch`` fails a run whose bag misses
any, and ``rc2 bag info`` prints the same table.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from rc2_bringup.bagio import Bag, BagError, normalize_topic
from rc2_core.timebase import nearest_step


def header_stamp_ns(data: bytes) -> int:
    """header.stamp [ns] of a serialized stamped message (CDR: 4-byte encapsulation, then int32 sec, uint32 nsec).

    -1 for data too short to hold one; big-endian encapsulations (kind 0x0000) are read as such.
    """
    if len(data) < 12:
        return -1
    order = "<" if data[1] & 1 else ">"
    sec, nsec = struct.unpack_from(order + "iI", data, 4)
    return int(sec) * 1_000_000_000 + int(nsec)


@dataclass(frozen=True)
class TopicCount:
    """Steps a topic holds against the steps it must hold."""

    topic: str
    got: int  # distinct steps present (of the expected ones)
    expected: int
    first_missing_s: float | None  # sim time of the first missing step [s], None when complete
    messages: int  # messages on the topic, repetitions included

    @property
    def complete(self) -> bool:
        return self.got == self.expected

    def line(self) -> str:
        miss = "" if self.complete else f", first missing at t = {self.first_missing_s:.6f} s"
        return f"{self.topic} {self.got}/{self.expected} steps ({self.messages} messages{miss})"


def steps_present(bag: Bag, topic: str, rate_hz: float) -> set[int]:
    """Steps k whose stamp (within half a step) appears on ``topic``."""
    half = 0.5e9 / rate_hz
    out: set[int] = set()
    for _t, raw in bag.raw_messages(topic):
        k, err = nearest_step(header_stamp_ns(raw), rate_hz)
        if abs(err) < half and k >= 0:
            out.add(k)
    return out


def count_steps(bag: Bag, topic: str, first: int, last: int, rate_hz: float) -> TopicCount:
    """Which of the steps ``first..last`` (inclusive) ``topic`` holds; a topic absent from the bag holds none."""
    name = normalize_topic(topic)
    expected = range(first, last + 1)
    try:
        present = steps_present(bag, name, rate_hz)
        n_msgs = len(bag.raw_messages(name))
    except BagError:
        present, n_msgs = set(), 0
    missing = [k for k in expected if k not in present]
    return TopicCount(name, len(expected) - len(missing), len(expected),
                      None if not missing else missing[0] / rate_hz, n_msgs)


def check_lockstep(bag: Bag, state_topic: str, answer_topics: list[str], final_k: int,
                   rate_hz: float, state_streams: list[str] | None = None) -> list[TopicCount]:
    """Counts of the state topic (steps 0..K), of each answer topic (0..K-1) and of each of the simulator's
    other per-state streams (0..K: ground truth, sensor readings published with every state)."""
    out = [count_steps(bag, state_topic, 0, final_k, rate_hz)]
    out += [count_steps(bag, t, 0, final_k - 1, rate_hz) for t in answer_topics]
    out += [count_steps(bag, t, 0, final_k, rate_hz) for t in state_streams or []]
    return out


def expected_steps(bag_dir: str | Path) -> list[dict[str, Any]]:
    """What ``rc2 launch`` said a bag must hold (``BAG/launch/expected_steps.yaml``); [] for other bags."""
    path = Path(bag_dir) / "launch" / "expected_steps.yaml"
    if not path.is_file():
        return []
    data = yaml.safe_load(path.read_text()) or []
    return [d for d in data if isinstance(d, dict)]


def check_expected(bag: Bag, bag_dir: str | Path) -> list[TopicCount]:
    """:func:`check_lockstep` for every simulator of the run that wrote the bag."""
    out: list[TopicCount] = []
    for d in expected_steps(bag_dir):
        out += check_lockstep(bag, str(d["state_topic"]), [str(t) for t in d.get("answer_topics", [])],
                              int(d["final_k"]), float(d["rate_hz"]),
                              [str(t) for t in d.get("state_streams", [])])
    return out
