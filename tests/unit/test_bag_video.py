"""``rc2 bag video`` (issue 17, Robot visualisation): the video decodes to one frame per image, of
the image's size, at the stream's rate, with the image's colours (to the codec's loss)."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as Time
from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__Image as Image
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__Header as Header

from rc2_bringup import bag_cli
from rc2_bringup.bag_video import image_to_rgb

from .test_bag_io import T0_NS, write_bag

W, H, N = 64, 48, 12
RATE_HZ = 25.0  # sim-time rate of the stamps: the default fps
# H.264 at quality 8 of flat colour blocks: mean error of a few grey levels; 12 leaves a margin
# while a wrong channel order (red <-> blue, 255 apart) or a wrong frame (blocks moved) fails by far
COLOUR_TOL = 12.0


def frame(k: int) -> np.ndarray:
    """A moving red block and a fixed blue one on green: channel order and motion show."""
    img = np.zeros((H, W, 3), dtype=np.uint8)
    img[:, :, 1] = 160
    x = 2 * k
    img[8:24, x:x + 16] = [230, 20, 20]
    img[30:46, 40:60] = [20, 20, 230]
    return img


def image(k: int, encoding: str = "rgb8") -> Image:
    px = frame(k) if encoding == "rgb8" else frame(k)[:, :, ::-1]
    ns = round(k * 1e9 / RATE_HZ)
    return Image(header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="camera_optical"),
                 height=H, width=W, encoding=encoding, is_bigendian=0, step=3 * W,
                 data=np.ascontiguousarray(px).reshape(-1))


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8"])
def test_video_frames_size_and_colours(tmp_path: Path, encoding: str,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "bag"
    write_bag(bag, "mcap", {"/camera/image_raw": [(T0_NS + k * 40_000_000, image(k, encoding)) for k in range(N)]})
    out = tmp_path / "cam.mp4"
    assert bag_cli.main(["video", str(bag), "-o", str(out)]) == 0
    assert f"{N} frames {W}x{H} at 25 fps" in capsys.readouterr().out
    frames = np.stack(list(iio.imiter(out, plugin="FFMPEG")))  # decoded by the same bundled ffmpeg
    assert frames.shape == (N, H, W, 3)
    for k in range(N):
        assert np.mean(np.abs(frames[k].astype(float) - frame(k))) < COLOUR_TOL, k
    assert iio.immeta(out, plugin="FFMPEG")["fps"] == pytest.approx(RATE_HZ)


def test_fps_option_and_odd_size(tmp_path: Path) -> None:
    img = image(0)
    odd = Image(header=img.header, height=H - 1, width=W - 1, encoding="mono8", is_bigendian=0, step=W - 1,
                data=np.full((H - 1) * (W - 1), 200, dtype=np.uint8))
    bag = tmp_path / "bag"
    write_bag(bag, "mcap", {"/cam": [(T0_NS + k, odd) for k in range(3)]})
    out = tmp_path / "odd.mp4"
    assert bag_cli.main(["video", str(bag), "--topic", "/cam", "-o", str(out), "--fps", "10"]) == 0
    frames = np.stack(list(iio.imiter(out, plugin="FFMPEG")))
    assert frames.shape == (3, H, W, 3)  # padded to even by one edge row and column
    assert np.mean(np.abs(frames.astype(float) - 200.0)) < COLOUR_TOL
    assert iio.immeta(out, plugin="FFMPEG")["fps"] == pytest.approx(10.0)


def test_depth_and_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    depth = np.array([[1.0, 2.0], [np.nan, 3.0]], dtype="<f4")
    img = Image(header=image(0).header, height=2, width=2, encoding="32FC1", is_bigendian=0, step=8,
                data=np.frombuffer(depth.tobytes(), dtype=np.uint8))
    grey = image_to_rgb(img)[:, :, 0]
    assert grey.tolist() == [[0, 128], [0, 255]]  # (d - 1) / 2 * 255 rounded; NaN black
    bag = tmp_path / "bag"
    write_bag(bag, "mcap", {"/camera/image_raw": [(T0_NS, Image(header=img.header, height=2, width=2,
                                                                 encoding="yuv422", is_bigendian=0, step=4,
                                                                 data=np.zeros(8, dtype=np.uint8)))]})
    assert bag_cli.main(["video", str(bag), "-o", str(tmp_path / "x.mp4")]) == 1
    assert "encoding 'yuv422' is not supported" in capsys.readouterr().err
    assert bag_cli.main(["video", str(bag), "--topic", "/nope", "-o", str(tmp_path / "x.mp4")]) == 1
