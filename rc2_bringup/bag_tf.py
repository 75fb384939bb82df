"""``rc2 bag add-tf BAG --robot NAME``: give a bag ``/tf``, ``/tf_static`` and ``/robot_description``.

So that Foxglove's 3-D panel shows the robot moving from the bag alone:

- ``/robot_description`` (std_msgs/String, offered transient-local): the robot's URDF text, once,
  at the bag's start;
- ``/tf_static`` (tf2_msgs/TFMessage, transient-local): ``world`` -> the URDF's root link, identity
  (the simulator's fixed base stands at the world origin);
- ``/tf`` (tf2_msgs/TFMessage): for every ``/joint_states`` message, the pose of every other URDF
  link in the root link's frame, by forward kinematics (:meth:`rc2_control.model.RobotModel.fk`),
  stamped with the state's header stamp and written at its receive time.

No tf2_msgs wheel exists here: the messages are built and serialised with rosbags' type store.
The bag is rewritten (every original message kept, byte for byte) into a new directory that
then replaces the original; ``--output DIR`` writes elsewhere and leaves the original alone.
"""

from __future__ import annotations

import argparse
import math
import shutil
import struct
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin

from rc2_bringup.bagio import METADATA_VERSION, BagError, JazzyWriter, open_bag, typestore

WORLD_FRAME = "world"
LATCHED = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, QosTime(0, 0),
              QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
STREAM = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE, QosTime(0, 0),
             QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
NEW_TOPICS = ("/tf", "/tf_static", "/robot_description")


def urdf_links(urdf_text: str) -> tuple[str, list[str]]:
    """(root link, every link) of a URDF, links in file order."""
    root = ET.fromstring(urdf_text)
    links = [e.attrib["name"] for e in root.findall("link")]
    children = {e.find("child").attrib["link"] for e in root.findall("joint")  # type: ignore[union-attr]
                if e.find("child") is not None}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise BagError(f"URDF has {len(roots)} root links ({roots}); expected one")
    return roots[0], links


def quaternion_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method, w >= 0)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float)[:3, :3].tolist()
    tr = r00 + r11 + r22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, 0.25 * s]
    else:
        m = [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]
        i = max(range(3), key=lambda d: m[d][d])
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(0.0, 1.0 + m[i][i] - m[j][j] - m[k][k]))
        q = [0.0, 0.0, 0.0, 0.0]
        q[i] = 0.25 * s
        q[j] = (m[j][i] + m[i][j]) / s
        q[k] = (m[k][i] + m[i][k]) / s
        q[3] = (m[k][j] - m[j][k]) / s
    n = math.sqrt(sum(v * v for v in q))
    sign = 1.0 if q[3] >= 0 else -1.0
    return np.array([sign * v / n for v in q])


def _transform(store: Any, parent: str, child: str, T: np.ndarray, sec: int, nanosec: int) -> Any:
    types = store.types
    TS = types["geometry_msgs/msg/TransformStamped"]
    Header = types["std_msgs/msg/Header"]
    Time = types["builtin_interfaces/msg/Time"]
    Transform = types["geometry_msgs/msg/Transform"]
    Vector3 = types["geometry_msgs/msg/Vector3"]
    Quaternion = types["geometry_msgs/msg/Quaternion"]
    qx, qy, qz, qw = quaternion_xyzw(T[:3, :3])
    return TS(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=parent), child_frame_id=child,
              transform=Transform(translation=Vector3(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
                                  rotation=Quaternion(x=float(qx), y=float(qy), z=float(qz), w=float(qw))))


def tf_message_cdr(transforms: list[tuple[str, str, np.ndarray]], sec: int, nanosec: int) -> bytes:
    """A tf2_msgs/TFMessage of ``(parent, child, T_parent_child)`` serialised as CDR (little endian).

    The same bytes as rosbags' ``serialize_cdr`` (tests/unit/test_bag_tf.py checks it), without
    building message objects: about ten times faster, which matters for one /tf per joint state.
    """
    out = bytearray(b"\x00\x01\x00\x00")  # encapsulation: CDR_LE; alignment counts from after it

    def align(n: int) -> None:
        out.extend(b"\x00" * (-(len(out) - 4) % n))

    def string(text: str) -> None:
        data = text.encode() + b"\x00"
        align(4)
        out.extend(struct.pack("<I", len(data)) + data)

    out.extend(struct.pack("<I", len(transforms)))
    for parent, child, T in transforms:
        align(4)
        out.extend(struct.pack("<iI", sec, nanosec))
        string(parent)
        string(child)
        align(8)
        qx, qy, qz, qw = quaternion_xyzw(T[:3, :3])
        out.extend(struct.pack("<7d", float(T[0, 3]), float(T[1, 3]), float(T[2, 3]),
                               float(qx), float(qy), float(qz), float(qw)))
    return bytes(out)


def link_transforms(model: Any, root: str, links: list[str], q: np.ndarray) -> dict[str, np.ndarray]:
    """T_root_link for every link but the root, by ``model.fk``."""
    T_root = model.fk(q, root)
    T_root_inv = np.eye(4)  # rigid inverse: [R^T, -R^T p]
    T_root_inv[:3, :3] = T_root[:3, :3].T
    T_root_inv[:3, 3] = -T_root[:3, :3].T @ T_root[:3, 3]
    return {name: T_root_inv @ model.fk(q, name) for name in links if name != root}


def add_tf(bag_path: str | Path, robot: str, output: str | Path | None = None,
           joint_states: str = "/joint_states",
           static_frames: list[tuple[str, str, np.ndarray]] | None = None) -> Path:
    """Write the bag with /tf, /tf_static and /robot_description; returns the bag directory written.

    ``static_frames``: further ``(parent, child, T_parent_child)`` written into ``/tf_static`` (the
    camera's optical frame, for one); ``rc2 launch --record`` passes the simulator's camera.
    """
    from rc2_control.model import RobotModel

    src = Path(bag_path)
    model = RobotModel.from_robot(robot)
    urdf_text = Path(model.urdf_path).read_text()
    root, links = urdf_links(urdf_text)
    links = [n for n in links if n in model.frame_names]
    # in place: written under a temporary parent with the bag's own name (rosbags names the storage
    # file after its directory), then swapped in
    tmp_parent = src.with_name(f".{src.name}.add-tf")
    dst = Path(output) if output is not None else tmp_parent / src.name
    if dst.exists():
        raise BagError(f"{dst} exists")
    with open_bag(src) as bag:
        if any(c.topic in NEW_TOPICS for c in bag._reader.connections):
            raise BagError(f"{src} already has {', '.join(t for t in NEW_TOPICS if t in bag.topics)}")
    if output is None:
        shutil.rmtree(tmp_parent, ignore_errors=True)  # left by an add-tf that was killed
        tmp_parent.mkdir()
    try:
        _rewrite(src, dst, model, urdf_text, root, links, joint_states, static_frames or [])
    except BaseException:
        shutil.rmtree(tmp_parent if output is None else dst, ignore_errors=True)
        raise
    if output is None:
        for extra in src.iterdir():  # what else lives in the bag directory (a run's launch/ files) stays
            if extra.name != "metadata.yaml" and extra.suffix not in (".mcap", ".db3") \
                    and not (dst / extra.name).exists():
                if extra.is_dir():
                    shutil.copytree(extra, dst / extra.name, symlinks=True)
                else:
                    shutil.copy2(extra, dst / extra.name)
        backup = src.with_name(f".{src.name}.add-tf.orig")
        src.rename(backup)
        dst.rename(src)
        shutil.rmtree(backup)
        shutil.rmtree(tmp_parent)
        return src
    return dst


def _rewrite(src: Path, dst: Path, model: Any, urdf_text: str, root: str, links: list[str],
             joint_states: str, static_frames: list[tuple[str, str, np.ndarray]]) -> None:
    store = typestore()
    TFMessage = store.types["tf2_msgs/msg/TFMessage"]
    String = store.types["std_msgs/msg/String"]
    with open_bag(src) as bag:
        reader = bag._reader
        js = bag.joint_states(joint_states, repeats=True)  # one /tf per message, repetitions too
        plugin = StoragePlugin.MCAP if bag.storage_id == "mcap" else StoragePlugin.SQLITE3
        writer = JazzyWriter(dst, version=METADATA_VERSION, storage_plugin=plugin)
        writer.open()
        try:
            conns = {}
            for c in reader.connections:
                conns[c.id] = writer.add_connection(
                    c.topic, c.msgtype, msgdef=c.msgdef.data or None, rihs01=c.digest or None,
                    typestore=store, offered_qos_profiles=list(getattr(c.ext, "offered_qos_profiles", [])))
            c_desc = writer.add_connection("/robot_description", "std_msgs/msg/String", typestore=store,
                                           offered_qos_profiles=[LATCHED])
            c_static = writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store,
                                             offered_qos_profiles=[LATCHED])
            c_tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store,
                                         offered_qos_profiles=[STREAM])
            t0 = bag.start_ns
            sec0, nsec0 = divmod(int(js.stamp_ns[0]) if len(js) else 0, 1_000_000_000)
            writer.write(c_desc, t0, store.serialize_cdr(String(data=urdf_text), "std_msgs/msg/String"))
            static = TFMessage(transforms=[_transform(store, WORLD_FRAME, root, np.eye(4), sec0, nsec0)]
                               + [_transform(store, parent, child, np.asarray(T, dtype=float), sec0, nsec0)
                                  for parent, child, T in static_frames])
            writer.write(c_static, t0, store.serialize_cdr(static, "tf2_msgs/msg/TFMessage"))
            # the original messages, with one /tf after each joint state (same receive time)
            tf_at = iter(range(len(js)))
            names = list(js.names)
            order = [names.index(j) for j in model.joint_names] if set(model.joint_names) <= set(names) else None
            last: tuple[int, bytes, bytes] | None = None  # (stamp, q bytes, /tf bytes): a repeated state
            js_topic = bag._check_topic(joint_states)
            for conn, t, data in reader.messages():
                writer.write(conns[conn.id], t, data)
                if conn.topic == js_topic:
                    k = next(tf_at)
                    q = js.position[k] if order is None else js.position[k][order]
                    stamp = int(js.stamp_ns[k])
                    if last is None or last[0] != stamp or last[1] != q.tobytes():
                        sec, nsec = divmod(stamp, 1_000_000_000)
                        tf = tf_message_cdr([(root, name, T) for name, T in
                                             link_transforms(model, root, links, q).items()], sec, nsec)
                        last = (stamp, q.tobytes(), tf)
                    writer.write(c_tf, t, last[2])
        finally:
            writer.close()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", metavar="DIR", help="bag directory")
    p.add_argument("--robot", required=True, help="robot name (config/robots) or URDF path")
    p.add_argument("-o", "--output", default=None, help="write a new bag here (default: rewrite DIR in place)")
    p.add_argument("--joint-states", default="/joint_states", help="JointState topic to take q from")


def main_args(ns: argparse.Namespace) -> int:
    out = add_tf(ns.bag, ns.robot, ns.output, ns.joint_states)
    sys.stdout.write(f"wrote /tf, /tf_static, /robot_description into {out}\n")
    return 0
