"""Reading rosbag2 bags (MCAP or sqlite3) into typed messages and numpy arrays, and rebuilding them.

Everything that looks at a recorded experiment goes through here: tests (``run_scenario(...).bag``),
plots (``rc2 bag plot``) and ``rc2 bag info``. Messages are deserialized with rosbags' typestore for
ROS 2 Jazzy (types the store does not know are registered from the definitions stored in the bag).

    with open_bag("out/run1") as bag:
        js = bag.joint_states()          # js.t (N,), js.position (N, n), js.names
        t, y, labels = bag.series("controller/ee_pose", "pose.position.x")

Two time axes exist for every message: the *receive* time (the bag's message timestamp, wall clock
of the recorder, int ns since the epoch) and, for stamped messages, the *header* stamp (sim time in
lockstep runs: t_k = k / rate_hz). Arrays named ``t`` are header stamps in seconds.

:func:`reindex` rebuilds ``metadata.yaml`` from the storage files of a bag whose recorder was killed
(SIGKILL, power loss): a truncated MCAP without summary section is rewritten from its complete
records, an sqlite3 database is rolled back to its last commit.

References: rosbag2 bag format (metadata version 9, MCAP ``ros2`` profile, sqlite3 schema 4);
issue 3 (recorder and bag tools).
"""

from __future__ import annotations

import dataclasses
import io
import os
import re
import sqlite3
import struct
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Final

import numpy as np
import numpy.typing as npt
from rosbags.interfaces import (
    Connection,
    ConnectionExtRosbag2,
    MessageDefinition,
    MessageDefinitionFormat,
)
from rosbags.rosbag2 import Reader, Writer
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.rosbag2.storage_mcap import McapReader, McapWriter, decompress
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore
from ruamel.yaml import YAML

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

METADATA_VERSION: Final = 9  # rosbag2 metadata version written and read (Jazzy)
MCAP_MAGIC = b"\x89MCAP0\r\n"
STORAGE_SUFFIXES = {".mcap": "mcap", ".db3": "sqlite3"}
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"


class BagError(Exception):
    """A bag cannot be opened, read or rebuilt; the message says which bag and why."""


ROS_DISTRO: Final = "jazzy"


class JazzyWriter(Writer):
    """rosbags' Writer whose metadata names the distro as rosbag2 Jazzy does (``ros_distro: jazzy``).

    rosbags writes ``ros_distro: rosbags`` into metadata.yaml and into the MCAP's embedded
    metadata; this writer writes ``jazzy`` in both. (The type hash of each topic is in
    metadata.yaml's ``type_description_hash`` already; rosbags cannot add rosbag2's
    ``topic_type_hash`` to the MCAP channel records.)
    """

    def close(self) -> None:
        storage = self.storage
        if storage is not None:
            inner = storage.close

            def close_storage(version: int, metadata: str) -> None:
                inner(version, metadata.replace("ros_distro: rosbags", f"ros_distro: {ROS_DISTRO}"))

            storage.close = close_storage  # type: ignore[method-assign]
        super().close()
        text = self.metapath.read_text()
        self.metapath.write_text(text.replace("ros_distro: rosbags", f"ros_distro: {ROS_DISTRO}"))


_TYPESTORE: Typestore | None = None


def typestore() -> Typestore:
    """The shared rosbags typestore for ROS 2 Jazzy (built once, about 60 ms)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def normalize_topic(topic: str) -> str:
    """``joint_states`` -> ``/joint_states`` (bags store fully qualified names)."""
    return topic if topic.startswith("/") else "/" + topic


# --- arrays of joint states and plotted series ----------------------------------------------------


@dataclasses.dataclass(frozen=True)
class JointStates:
    """A JointState topic as arrays, one row per message in receive order.

    Attributes:
        t: (N,) header stamps [s].
        stamp_ns: (N,) header stamps [ns] (exact; compare lockstep stamps with these).
        t_receive: (N,) receive times [s since the epoch] (float64: about 0.2 µs resolution).
        receive_ns: (N,) receive times [ns since the epoch] (the bag's message timestamps, exact).
        position, velocity, effort: (N, n) in joint order ``names`` [rad, rad/s, N·m or m, m/s, N];
            NaN where a message left that field (or that joint) empty.
        names: the n joint names ("0", "1", ... when the messages name no joints).
    """

    t: FloatArray
    stamp_ns: IntArray
    t_receive: FloatArray
    receive_ns: IntArray
    position: FloatArray
    velocity: FloatArray
    effort: FloatArray
    names: tuple[str, ...]

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclasses.dataclass(frozen=True)
class Series:
    """One plotted quantity: ``values[:, j]`` against ``t``; iterable as ``t, values, labels``.

    Attributes:
        t: (N,) time [s]: header stamps, or receive time relative to the bag's first message.
        values: (N, k) values of the field (k = 1 for a scalar field).
        labels: k labels, e.g. ``position[joint1]`` or ``pose.position.x``.
        axis: ``header`` or ``receive``: which time ``t`` is.
    """

    t: FloatArray
    values: FloatArray
    labels: tuple[str, ...]
    axis: str = "header"

    def __iter__(self) -> Iterator[Any]:
        return iter((self.t, self.values, self.labels))


# --- fast CDR path for JointState -----------------------------------------------------------------


def _align(pos: int, size: int) -> int:
    """Align a CDR offset (counted from the end of the 4-byte encapsulation header)."""
    rel = pos - 4
    return 4 + (rel + size - 1) // size * size


def _joint_state_layout(raw: bytes) -> tuple[tuple[str, ...], list[tuple[int, int]]] | None:
    """Names and (offset, count) of position/velocity/effort in one little-endian JointState CDR."""
    if len(raw) < 16 or raw[0:2] != b"\x00\x01":
        return None
    pos = 12  # encapsulation (4) + stamp sec/nanosec (8)
    try:
        (n,) = struct.unpack_from("<I", raw, pos)  # frame_id
        pos += 4 + n
        pos = _align(pos, 4)
        (count,) = struct.unpack_from("<I", raw, pos)
        pos += 4
        names = []
        for _ in range(count):
            pos = _align(pos, 4)
            (n,) = struct.unpack_from("<I", raw, pos)
            names.append(raw[pos + 4:pos + 4 + n - 1].decode())
            pos += 4 + n
        arrays = []
        for _ in range(3):
            pos = _align(pos, 4)
            (count,) = struct.unpack_from("<I", raw, pos)
            pos += 4
            if count:
                pos = _align(pos, 8)
            arrays.append((pos, count))
            pos += 8 * count
    except (struct.error, UnicodeDecodeError):
        return None
    if not 0 <= len(raw) - pos < 8:  # allow trailing CDR padding only
        return None
    return tuple(names), arrays


def _index_names(n: int) -> tuple[str, ...]:
    """Names for the columns of a JointState that gives values but no joint names: "0", "1", ..."""
    return tuple(str(i) for i in range(n))


def _joint_states_fast(raws: Sequence[bytes]) -> tuple[IntArray, list[FloatArray], tuple[str, ...]] | None:
    """Vectorised decoding when every message has the same byte layout (same names and sizes).

    Returns None (use the generic path) unless every byte outside the stamp and the float arrays is
    identical to the first message's, which proves the layout is shared.
    """
    if not raws:
        return None
    length = len(raws[0])
    if any(len(r) != length for r in raws):
        return None
    layout = _joint_state_layout(raws[0])
    if layout is None:
        return None
    names, arrays = layout
    if not names:  # unnamed joints: columns by index
        names = _index_names(max(count for _, count in arrays))
    mat = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), length)
    variable = np.zeros(length, dtype=bool)
    variable[4:12] = True
    for off, count in arrays:
        variable[off:off + 8 * count] = True
    fixed = ~variable
    if not np.array_equal(mat[:, fixed], np.broadcast_to(mat[0, fixed], (len(raws), int(fixed.sum())))):
        return None
    stamp = np.ascontiguousarray(mat[:, 4:12])
    sec = stamp[:, 0:4].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = stamp[:, 4:8].copy().view("<u4")[:, 0].astype(np.int64)
    fields: list[FloatArray] = []
    for off, count in arrays:
        if count == len(names) and count:
            fields.append(np.ascontiguousarray(mat[:, off:off + 8 * count]).view("<f8").astype(np.float64))
        else:
            fields.append(np.full((len(raws), len(names)), np.nan))
    return sec * 1_000_000_000 + nsec, fields, names


# --- the bag ----------------------------------------------------------------------------------------


class Bag:
    """A rosbag2 bag opened for reading (a context manager, or a plain object closed on :meth:`close`).

    Args:
        path: bag directory (with ``metadata.yaml``) or a single ``.mcap`` / ``.db3`` file.

    Raises:
        BagError: the path does not exist, has no metadata (see :func:`reindex`) or cannot be read.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f"{self.path}: no such bag")
        if self.path.is_dir() and not (self.path / "metadata.yaml").exists():
            raise BagError(f"{self.path}: no metadata.yaml (was the recorder killed?); "
                           f"run 'rc2 bag reindex {self.path}' to rebuild it")
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except (ReaderError, OSError, KeyError, ValueError) as exc:
            raise BagError(f"{self.path}: cannot open bag: {exc}") from exc
        self._open = True
        self._raw: dict[str, list[tuple[int, bytes]]] = {}
        self._msgs: dict[str, list[tuple[int, Any]]] = {}
        self._registered: set[str] = set()

    # context manager
    def __enter__(self) -> Bag:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Close the storage files (idempotent)."""
        if self._open:
            self._open = False
            self._reader.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # best effort at interpreter exit
            pass

    # metadata
    @property
    def topics(self) -> dict[str, tuple[str, int]]:
        """Topic name -> (message type, message count), sorted by name."""
        return {name: (info.msgtype or "", info.msgcount) for name, info in sorted(self._reader.topics.items())}

    @property
    def storage_id(self) -> str:
        """``mcap`` or ``sqlite3``."""
        storage = self._reader.storage
        if isinstance(storage, McapReader):
            return "mcap"
        if isinstance(storage, Sqlite3Reader):
            return "sqlite3"
        storages = getattr(storage, "storages", [])
        return "mcap" if storages and isinstance(storages[0], McapReader) else "sqlite3"

    @property
    def files(self) -> list[Path]:
        """The storage files of the bag."""
        if self.path.is_file():
            return [self.path]
        return sorted(p for p in self.path.iterdir() if p.suffix in STORAGE_SUFFIXES)

    @property
    def message_count(self) -> int:
        return int(self._reader.message_count)

    @property
    def start_ns(self) -> int:
        """Receive time of the first message [ns since the epoch] (0 for an empty bag)."""
        return int(self._reader.start_time) if self.message_count else 0

    @property
    def end_ns(self) -> int:
        """Receive time of the last message [ns since the epoch] (0 for an empty bag)."""
        return int(self._reader.end_time) - 1 if self.message_count else 0

    @property
    def duration_s(self) -> float:
        """Time between the first and the last message received [s]."""
        return (self.end_ns - self.start_ns) * 1e-9 if self.message_count else 0.0

    def _check_topic(self, topic: str) -> str:
        if not self._open:
            raise BagError(f"{self.path}: bag is closed")
        name = normalize_topic(topic)
        if name not in self._reader.topics:
            raise BagError(f"{self.path}: no topic '{name}' (topics: {', '.join(self.topics) or 'none'})")
        return name

    def msgtype(self, topic: str) -> str:
        """The message type of ``topic`` (``sensor_msgs/msg/JointState``)."""
        return self.topics[self._check_topic(topic)][0]

    # messages
    def raw_messages(self, topic: str) -> list[tuple[int, bytes]]:
        """``[(receive time [ns], serialized CDR bytes), ...]`` of ``topic`` in receive order."""
        name = self._check_topic(topic)
        if name not in self._raw:
            conns = [c for c in self._reader.connections if c.topic == name]
            try:
                out = [(int(t), bytes(data)) for _c, t, data in self._reader.messages(connections=conns)]
            except (ReaderError, OSError) as exc:
                raise BagError(f"{self.path}: cannot read '{name}': {exc}") from exc
            out.sort(key=lambda m: m[0])
            self._raw[name] = out
        return self._raw[name]

    def _ensure_type(self, msgtype: str, topic: str) -> None:
        store = typestore()
        if msgtype in store.types or msgtype in self._registered:
            return
        for conn in self._reader.connections:
            if conn.topic == topic and conn.msgdef.format == MessageDefinitionFormat.MSG and conn.msgdef.data:
                store.register(get_types_from_msg(conn.msgdef.data, msgtype))
                self._registered.add(msgtype)
                return
        raise BagError(f"{self.path}: type '{msgtype}' of '{topic}' is unknown and the bag has no definition")

    def messages(self, topic: str) -> list[tuple[int, Any]]:
        """``[(receive time [ns], message), ...]`` of ``topic``, deserialized (rosbags dataclasses,
        float arrays as numpy arrays), in receive order."""
        name = self._check_topic(topic)
        if name not in self._msgs:
            msgtype = self.msgtype(name)
            self._ensure_type(msgtype, name)
            store = typestore()
            try:
                self._msgs[name] = [(t, store.deserialize_cdr(raw, msgtype)) for t, raw in self.raw_messages(name)]
            except Exception as exc:  # rosbags raises several types on bad CDR
                raise BagError(f"{self.path}: cannot deserialize '{name}' ({msgtype}): {exc}") from exc
        return self._msgs[name]

    def joint_states(self, topic: str = "/joint_states", repeats: bool = False) -> JointStates:
        """A sensor_msgs/JointState topic as arrays (fast path: about 0.1 s for 60 000 messages).

        A lockstep simulator publishes a state again (same stamp, same content) while it is unanswered, and
        its participants answer again: such repetitions, which follow their original, are left out unless
        ``repeats`` is true, so that there is one row per step.

        Raises:
            BagError: unknown topic, or not a JointState topic.
        """
        name = self._check_topic(topic)
        if self.msgtype(name) != JOINT_STATE_TYPE:
            raise BagError(f"{self.path}: '{name}' is {self.msgtype(name)}, not {JOINT_STATE_TYPE}")
        raws = self.raw_messages(name)
        t_recv = np.array([t for t, _ in raws], dtype=np.int64)
        fast = _joint_states_fast([r for _, r in raws])
        if fast is not None:
            stamp_ns, (pos, vel, eff), names = fast
        else:
            stamp_ns, (pos, vel, eff), names = self._joint_states_generic(name)
        if not repeats and stamp_ns.size > 1:
            keep = np.ones(stamp_ns.size, dtype=bool)
            keep[1:] = stamp_ns[1:] != stamp_ns[:-1]
            if not keep.all():
                stamp_ns, t_recv = stamp_ns[keep], t_recv[keep]
                pos, vel, eff = pos[keep], vel[keep], eff[keep]
        return JointStates(t=stamp_ns.astype(np.float64) * 1e-9, stamp_ns=stamp_ns,
                           t_receive=t_recv.astype(np.float64) * 1e-9, receive_ns=t_recv,
                           position=pos, velocity=vel, effort=eff, names=names)

    def _joint_states_generic(self, topic: str) -> tuple[IntArray, list[FloatArray], tuple[str, ...]]:
        msgs = [m for _, m in self.messages(topic)]
        names: list[str] = []
        def joint_names(m: Any) -> tuple[str, ...]:
            return tuple(m.name) or _index_names(max(len(m.position), len(m.velocity), len(m.effort)))

        for m in msgs:
            names.extend(n for n in joint_names(m) if n not in names)
        col = {n: j for j, n in enumerate(names)}
        out = [np.full((len(msgs), len(names)), np.nan) for _ in range(3)]
        for i, m in enumerate(msgs):
            cols = [col[n] for n in joint_names(m)]
            for k, field in enumerate((m.position, m.velocity, m.effort)):
                if len(field) == len(cols) and len(field):
                    out[k][i, cols] = field
        stamp = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs],
                         dtype=np.int64)
        return stamp, out, tuple(names)

    def series(self, topic: str, field: str, x: str = "auto") -> Series:
        """Values of ``field`` of every message of ``topic`` against time, for plots.

        Args:
            topic: topic name (leading ``/`` optional).
            field: attribute path, e.g. ``position`` (one column per joint, labelled by name for
                JointState), ``pose.position.x``, ``wrench.force``, ``status[0].level``, ``data``.
            x: ``header`` (header stamps [s]), ``receive`` (receive time relative to the bag's first
                message [s]), or ``auto`` (header when the message has one).

        Raises:
            BagError: unknown topic, field or time axis, or a non-numeric field.
        """
        name = self._check_topic(topic)
        if x not in ("auto", "header", "receive"):
            raise BagError(f"x must be header, receive or auto, not '{x}'")
        if self.msgtype(name) == JOINT_STATE_TYPE and field in ("position", "velocity", "effort"):
            js = self.joint_states(name)
            if x == "receive":
                return Series(js.t_receive - self.start_ns * 1e-9, getattr(js, field),
                              tuple(f"{field}[{n}]" for n in js.names), "receive")
            return Series(js.t, getattr(js, field), tuple(f"{field}[{n}]" for n in js.names), "header")
        msgs = self.messages(name)
        if not msgs:
            return Series(np.zeros(0), np.zeros((0, 0)), (), "receive" if x == "receive" else "header")
        first = msgs[0][1]
        has_header = hasattr(first, "header") and hasattr(first.header, "stamp")
        if x == "header" and not has_header:
            raise BagError(f"'{name}' ({self.msgtype(name)}) has no header; use x='receive'")
        axis = "header" if x == "header" or (x == "auto" and has_header) else "receive"
        if axis == "header":
            t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in msgs])
        else:
            t = (np.array([tr for tr, _ in msgs], dtype=np.int64) - self.start_ns).astype(np.float64) * 1e-9
        rows = [_numeric_leaves(_get_field(m, field, name), field) for _, m in msgs]
        width = max(len(r) for r in rows)
        values = np.full((len(rows), width), np.nan)
        for i, r in enumerate(rows):
            values[i, :len(r)] = [v for _, v in r]
        labels = [lab for lab, _ in max(rows, key=len)]
        joint_names = getattr(first, "name", None)
        if isinstance(joint_names, list) and len(joint_names) == width and re.fullmatch(r"\w+", field):
            labels = [f"{field}[{n}]" for n in joint_names]
        return Series(t, values, tuple(labels), axis)


_FIELD_PATH = re.compile(r"[A-Za-z_]\w*(\[-?\d+\])*(\.[A-Za-z_]\w*(\[-?\d+\])*)*")
_PATH_TOKEN = re.compile(r"([A-Za-z_]\w*)|\[(-?\d+)\]")


def _get_field(msg: Any, path: str, topic: str) -> Any:
    """``msg.<path>`` for a path like ``pose.position.x`` or ``status[0].level``."""
    if not _FIELD_PATH.fullmatch(path):
        raise BagError(f"'{topic}': bad field path '{path}' (expected e.g. pose.position.x or position[0])")
    value = msg
    for m in _PATH_TOKEN.finditer(path):
        attr, index = m.group(1), m.group(2)
        try:
            value = getattr(value, attr) if attr is not None else value[int(index)]
        except (AttributeError, IndexError, TypeError) as exc:
            raise BagError(f"'{topic}': no field '{path}' ({exc})") from exc
    return value


def _numeric_leaves(value: Any, prefix: str) -> list[tuple[str, float]]:
    """Flatten a field (number, array, list or nested message) into labelled floats."""
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        return [(prefix, float(value))]
    if isinstance(value, np.ndarray):
        flat = value.ravel()
        return [(f"{prefix}[{i}]", float(v)) for i, v in enumerate(flat)]
    if isinstance(value, (list, tuple)):
        out: list[tuple[str, float]] = []
        for i, v in enumerate(value):
            out.extend(_numeric_leaves(v, f"{prefix}[{i}]"))
        return out
    if dataclasses.is_dataclass(value):
        out = []
        for f in dataclasses.fields(value):
            if not f.name.startswith("__"):
                out.extend(_numeric_leaves(getattr(value, f.name), f"{prefix}.{f.name}"))
        return out
    raise BagError(f"field '{prefix}' is not numeric ({type(value).__name__})")


def open_bag(path: str | os.PathLike[str]) -> Bag:
    """Open a bag directory (or a single .mcap/.db3 file) for reading; usable with ``with``."""
    return Bag(path)


# --- reindex -----------------------------------------------------------------------------------------


@dataclasses.dataclass
class ReindexReport:
    """What :func:`reindex` found and did.

    Attributes:
        files: storage files, in bag order.
        repaired: files rewritten from their complete records (truncated MCAP).
        message_count: messages in the rebuilt bag.
        topics: topic -> (type, count).
    """

    files: list[str]
    repaired: list[str]
    message_count: int
    topics: dict[str, tuple[str, int]]


def _read_exact(bio: io.BufferedReader | io.BytesIO, n: int) -> bytes | None:
    data = bio.read(n)
    return data if len(data) == n else None


def _records(bio: io.BufferedReader | io.BytesIO) -> Iterator[tuple[int, bytes]]:
    """(opcode, content) of each complete MCAP record until end of data or a truncated record."""
    while True:
        head = _read_exact(bio, 9)
        if head is None:
            return
        op, length = head[0], struct.unpack_from("<Q", head, 1)[0]
        if op == 0x0F or op == 0x02:  # DataEnd or Footer: the data section is over
            return
        content = _read_exact(bio, length)
        if content is None:
            return
        yield op, content


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, pos)
    return buf[pos + 4:pos + 4 + n].decode(), pos + 4 + n


def _salvage_mcap(src: Path, dst_dir: Path) -> Path:
    """Rewrite the complete schemas, channels and messages of a (truncated) MCAP into a valid file.

    Returns the new file, ``dst_dir/<src stem>.mcap``, written with rosbags' MCAP writer (with
    chunk index and summary).

    Raises:
        BagError: ``src`` is not an MCAP file of the ros2 profile.
    """
    schemas: dict[int, tuple[str, str, str]] = {}  # id -> (name, encoding, data)
    conns: dict[int, Connection] = {}
    added_types: set[str] = set()
    target = dst_dir / src.stem
    target.mkdir()
    writer = McapWriter(target, CompressionMode.NONE)
    fmtmap = {"ros2msg": MessageDefinitionFormat.MSG, "ros2idl": MessageDefinitionFormat.IDL}

    def handle(op: int, rec: bytes) -> None:
        if op == 0x03:  # schema
            (sid,) = struct.unpack_from("<H", rec, 0)
            name, p = _string(rec, 2)
            enc, p = _string(rec, p)
            data, p = _string(rec, p)
            schemas[sid] = (name, enc, data)
        elif op == 0x04:  # channel
            cid, sid = struct.unpack_from("<HH", rec, 0)
            topic, p = _string(rec, 4)
            msg_enc, p = _string(rec, p)
            (mlen,) = struct.unpack_from("<I", rec, p)
            meta = rec[p + 4:p + 4 + mlen]
            name, enc, data = schemas.get(sid, ("", "", ""))
            qos_text = ""
            q = 0
            while q < len(meta):
                key, q = _string(meta, q)
                val, q = _string(meta, q)
                if key == "offered_qos_profiles":
                    qos_text = val
            if cid in conns:
                return
            conn = Connection(id=cid, topic=topic, msgtype=name,
                              msgdef=MessageDefinition(fmtmap.get(enc, MessageDefinitionFormat.MSG), data),
                              digest="", msgcount=0,
                              ext=ConnectionExtRosbag2(serialization_format=msg_enc,
                                                       offered_qos_profiles=parse_qos(qos_text)),
                              owner=None)
            if name not in added_types:
                writer.add_msgtype(conn)
                added_types.add(name)
            writer.add_connection(conn, qos_text)
            conns[cid] = conn
        elif op == 0x05:  # message
            cid, _seq, log_time = struct.unpack_from("<HIQ", rec, 0)
            if cid in conns:
                writer.write(conns[cid], log_time, rec[22:])

    try:
        with src.open("rb") as bio:
            if bio.read(8) != MCAP_MAGIC:
                raise BagError(f"{src}: not an MCAP file")
            for op, rec in _records(bio):
                if op == 0x01:
                    profile, _ = _string(rec, 0)
                    if profile != "ros2":
                        raise BagError(f"{src}: MCAP profile '{profile}' is not ros2")
                elif op == 0x06:  # chunk: start, end, uncompressed size, crc, compression, records
                    _s, _e, size, crc = struct.unpack_from("<QQQI", rec, 0)
                    compression, p = _string(rec, 28)
                    (csize,) = struct.unpack_from("<Q", rec, p)
                    try:
                        inner = decompress(rec[p + 8:p + 8 + csize], compression, size, crc)
                    except (ReaderError, ValueError, RuntimeError):
                        break  # a damaged chunk: keep what came before
                    for iop, irec in _records(io.BytesIO(inner)):
                        handle(iop, irec)
                else:
                    handle(op, rec)
    except (struct.error, UnicodeDecodeError) as exc:
        writer.abort()
        raise BagError(f"{src}: malformed MCAP record: {exc}") from exc
    except BaseException:
        writer.abort()
        raise
    writer.close(METADATA_VERSION, "")
    return writer.path


def _open_storage(path: Path) -> McapReader | Sqlite3Reader:
    reader: McapReader | Sqlite3Reader = McapReader(path) if path.suffix == ".mcap" else Sqlite3Reader(path)
    reader.open()
    return reader


def _recover_sqlite(path: Path) -> None:
    """Open the database read-write once so that sqlite rolls back a hot journal left by a kill."""
    try:
        conn = sqlite3.connect(str(path))
        try:
            conn.execute("SELECT count(*) FROM messages").fetchone()
            (status,) = conn.execute("PRAGMA quick_check").fetchone()
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        raise BagError(f"{path}: unusable sqlite3 database: {exc}") from exc
    if status != "ok":
        raise BagError(f"{path}: sqlite3 database is damaged: {status}")


def reindex(path: str | os.PathLike[str]) -> ReindexReport:
    """Rebuild ``metadata.yaml`` of a bag directory from its storage files.

    A truncated MCAP file (recorder killed: no summary, maybe a partial last record) is rewritten
    in place from its complete records; an sqlite3 database is rolled back to its last commit.
    An existing ``metadata.yaml`` is replaced.

    Args:
        path: the bag directory.

    Returns:
        What was found and repaired.

    Raises:
        BagError: no storage files, mixed storage kinds, or an unreadable file.
    """
    bag_dir = Path(path)
    if not bag_dir.is_dir():
        raise BagError(f"{bag_dir}: not a bag directory")
    files = sorted(p for p in bag_dir.iterdir() if p.is_file() and p.suffix in STORAGE_SUFFIXES)
    if not files:
        raise BagError(f"{bag_dir}: no .mcap or .db3 storage file to reindex")
    kinds = {STORAGE_SUFFIXES[p.suffix] for p in files}
    if len(kinds) > 1:
        raise BagError(f"{bag_dir}: mixed storage files {[p.name for p in files]}")
    storage_id = kinds.pop()
    repaired: list[str] = []
    for f in files:
        if storage_id == "sqlite3":
            _recover_sqlite(f)
            continue
        try:
            _open_storage(f).close()
        except (ReaderError, OSError, struct.error, AssertionError, ValueError):
            with tempfile.TemporaryDirectory(dir=bag_dir, prefix=".reindex-") as tmp:
                new = _salvage_mcap(f, Path(tmp))
                os.replace(new, f)
            repaired.append(f.name)

    store = typestore()
    topics: dict[tuple[str, str], dict[str, Any]] = {}
    file_infos: list[dict[str, Any]] = []
    start, end, total = 2**63 - 1, 0, 0
    for f in files:
        try:
            reader = _open_storage(f)
        except (ReaderError, OSError) as exc:
            raise BagError(f"{f}: cannot read after repair: {exc}") from exc
        try:
            md = reader.metadata
            for c in reader.connections:
                key = (c.topic, c.msgtype)
                ext = c.ext
                assert isinstance(ext, ConnectionExtRosbag2)
                entry = topics.setdefault(key, {"count": 0, "format": ext.serialization_format,
                                                "qos": ext.offered_qos_profiles, "digest": c.digest})
                entry["count"] += c.msgcount
                if not entry["digest"]:
                    try:
                        entry["digest"] = store.hash_rihs01(c.msgtype)
                    except Exception:  # type unknown to the store: leave the hash empty
                        entry["digest"] = ""
            if md.message_count:
                start, end = min(start, md.start_time), max(end, md.end_time - 1)
            total += md.message_count
            file_infos.append({
                "path": f.name,
                "starting_time": {"nanoseconds_since_epoch": md.start_time if md.message_count else 0},
                "duration": {"nanoseconds": md.end_time - 1 - md.start_time if md.message_count else 0},
                "message_count": md.message_count,
            })
        finally:
            reader.close()
    if not total:
        start = end = 0
    info = {
        "version": METADATA_VERSION,
        "storage_identifier": storage_id,
        "relative_file_paths": [f.name for f in files],
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": topic, "type": msgtype, "serialization_format": e["format"],
                                "offered_qos_profiles": dump_qos_v9(e["qos"]), "type_description_hash": e["digest"]},
             "message_count": e["count"]}
            for (topic, msgtype), e in topics.items()
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": file_infos,
        "custom_data": None,
        "ros_distro": "rosbags",
    }
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    yaml.width = 4096  # keep hashes and QoS on one line each
    tmp_meta = bag_dir / "metadata.yaml.tmp"
    with tmp_meta.open("w", encoding="utf8") as fh:
        yaml.dump({"rosbag2_bagfile_information": info}, fh)
    os.replace(tmp_meta, bag_dir / "metadata.yaml")
    return ReindexReport(files=[f.name for f in files], repaired=repaired, message_count=total,
                         topics={topic: (msgtype, e["count"]) for (topic, msgtype), e in sorted(topics.items())})
