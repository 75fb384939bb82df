"""``rc2 bag video BAG [--topic /camera/image_raw] -o out.mp4 [--fps F]``: a camera stream as a video.

Every sensor_msgs/Image of the topic becomes one frame, in receive order, encoded with H.264
(yuv420p, playable everywhere) by imageio with imageio-ffmpeg's bundled ffmpeg binary (no system
ffmpeg). Encodings: ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``, ``mono8`` and ``32FC1`` (a depth
image, scaled to grey over its finite range, NaN black). ``--fps`` defaults to the stream's own
rate in its header stamps (sim time), so the video plays at the simulation's speed; a frame of
odd width or height is padded by one edge row/column (yuv420p needs even sizes). PyAV was the
other candidate; its current release needs Python >= 3.12.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rc2_bringup.bagio import BagError, open_bag

IMAGE_TYPE = "sensor_msgs/msg/Image"
DEFAULT_FPS = 30.0  # a stream of one image, or without distinct stamps


def image_to_rgb(msg: Any) -> np.ndarray:
    """(H, W, 3) uint8 of a decoded sensor_msgs/Image; BagError on an unsupported or short image."""
    h, w, enc, step = int(msg.height), int(msg.width), str(msg.encoding), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    channels = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "32FC1": 4}
    if enc not in channels:
        raise BagError(f"image encoding '{enc}' is not supported (rgb8, bgr8, rgba8, bgra8, mono8, 32FC1)")
    row = w * channels[enc]
    if h <= 0 or w <= 0 or step < row or data.size < step * h:
        raise BagError(f"image {w}x{h} '{enc}' has {data.size} bytes, step {step}: too short")
    rows = data[:step * h].reshape(h, step)[:, :row]
    if enc == "32FC1":
        depth = rows.copy().view("<f4" if not msg.is_bigendian else ">f4").reshape(h, w).astype(np.float64)
        finite = np.isfinite(depth)
        grey = np.zeros((h, w), dtype=np.uint8)
        if finite.any():
            lo, hi = float(depth[finite].min()), float(depth[finite].max())
            grey[finite] = np.round(255.0 * (depth[finite] - lo) / (hi - lo if hi > lo else 1.0)).astype(np.uint8)
        return np.repeat(grey[:, :, None], 3, axis=2)
    if enc == "mono8":
        return np.repeat(rows.reshape(h, w, 1), 3, axis=2)
    px = rows.reshape(h, w, channels[enc])[:, :, :3]
    return np.ascontiguousarray(px[:, :, ::-1] if enc.startswith("bgr") else px)


def even(frame: np.ndarray) -> np.ndarray:
    """Pad an odd height/width by repeating the last row/column (yuv420p needs even sizes)."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if (h % 2 or w % 2) else frame


def stream_fps(stamps_s: np.ndarray) -> float:
    """The median rate of distinct header stamps [Hz], DEFAULT_FPS without two of them."""
    d = np.diff(np.unique(stamps_s))
    d = d[d > 0]
    return float(1.0 / np.median(d)) if d.size else DEFAULT_FPS


def write_video(bag_path: str | Path, output: str | Path, topic: str = "/camera/image_raw",
                fps: float | None = None) -> tuple[int, float, tuple[int, int]]:
    """Encode ``topic`` of the bag into ``output``; returns (frames, fps, (width, height))."""
    import imageio.v2 as imageio

    with open_bag(bag_path) as bag:
        if bag.msgtype(topic) != IMAGE_TYPE:
            raise BagError(f"'{topic}' is {bag.msgtype(topic)}, not {IMAGE_TYPE}")
        msgs = bag.messages(topic)
        if not msgs:
            raise BagError(f"'{topic}' has no messages")
        stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _t, m in msgs])
        rate = float(fps) if fps is not None else stream_fps(stamps)
        if not rate > 0:
            raise BagError(f"--fps must be positive, not {rate}")
        first = even(image_to_rgb(msgs[0][1]))
        out = Path(output)
        out.parent.mkdir(parents=True, exist_ok=True)
        writer = imageio.get_writer(out, format="FFMPEG", mode="I", fps=rate, codec="libx264",
                                    pixelformat="yuv420p", macro_block_size=1, quality=8)
        try:
            for _t, m in msgs:
                frame = even(image_to_rgb(m))
                if frame.shape != first.shape:
                    raise BagError(f"'{topic}': image size changed from {first.shape[1]}x{first.shape[0]} "
                                   f"to {frame.shape[1]}x{frame.shape[0]}")
                writer.append_data(frame)
        finally:
            writer.close()
    return len(msgs), rate, (first.shape[1], first.shape[0])


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", metavar="DIR", help="bag directory")
    p.add_argument("--topic", default="/camera/image_raw", help="sensor_msgs/Image topic (default /camera/image_raw)")
    p.add_argument("-o", "--output", required=True, help="video file to write (.mp4)")
    p.add_argument("--fps", type=float, default=None, help="frame rate (default: the stream's, from its stamps)")


def main_args(ns: argparse.Namespace) -> int:
    n, fps, (w, h) = write_video(ns.bag, ns.output, ns.topic, ns.fps)
    sys.stdout.write(f"wrote {ns.output}: {n} frames {w}x{h} at {fps:g} fps from {ns.topic}\n")
    return 0
