"""``rc2 bag info | plot | reindex | record`` without ROS traffic: output, exit codes, --help."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rc2_bringup import bag_cli
from rc2_bringup.bagio import open_bag

from .test_bag_io import sample_topics, write_bag, write_flushed_mcap

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def bag_dir(tmp_path: Path) -> Path:
    write_bag(tmp_path / "bag", "mcap", sample_topics(np.random.default_rng(7)))
    return tmp_path / "bag"


@pytest.mark.parametrize("sub", [[], ["record"], ["info"], ["plot"], ["reindex"]])
def test_help_for_every_subcommand(sub: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_cli.main([*sub, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: rc2 bag{' ' + sub[0] if sub else ''}")


def test_info_lists_topics_types_counts_and_duration(bag_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_cli.main(["info", str(bag_dir)]) == 0
    out = capsys.readouterr().out
    assert "Storage id:        mcap" in out
    # the fields of ros2 bag info (Jazzy), in its order; rosbags' writer names itself as the distro
    heads = [ln[:19] for ln in out.splitlines() if ln and not ln.startswith(" ")]
    assert heads == ["Files:             ", "Bag size:          ", "Storage id:        ", "ROS Distro:        ",
                     "Duration:          ", "Start:             ", "End:               ", "Messages:          ",
                     "Topic information: ", "Service:           ", "Service information"]
    assert "ROS Distro:        rosbags" in out
    assert "Messages:          560" in out
    # the first and the last message are Strings, received at +3 ns and at 900 ms + 3 ns
    assert "Duration:          0.900000000s" in out
    lines = {ln.split("|")[0].split("Topic:")[1].strip(): ln for ln in out.splitlines() if "Topic:" in ln}
    assert set(lines) == {"/chatter", "/collision/wrench", "/joint_states"}
    assert "Type: sensor_msgs/msg/JointState | Count: 500 |" in lines["/joint_states"]
    assert "Type: geometry_msgs/msg/WrenchStamped | Count: 50 |" in lines["/collision/wrench"]
    assert "Type: std_msgs/msg/String | Count: 10 |" in lines["/chatter"]


def test_info_of_a_killed_bag_says_reindex(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_flushed_mcap(tmp_path / "live", n_msgs=50, flush_every=25)
    assert bag_cli.main(["info", str(tmp_path / "live")]) == 1
    assert f"rc2 bag reindex {tmp_path / 'live'}" in capsys.readouterr().err
    assert bag_cli.main(["reindex", str(tmp_path / "live")]) == 0
    out = capsys.readouterr().out
    assert "live.mcap (rewritten from its complete records)" in out
    assert "/joint_states | sensor_msgs/msg/JointState | 50" in out
    assert bag_cli.main(["info", str(tmp_path / "live")]) == 0
    assert "Messages:          50" in capsys.readouterr().out


def test_plot_writes_png_with_one_line_per_joint(bag_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "plots" / "q.png"
    assert bag_cli.main(["plot", str(bag_dir), "/joint_states", "position", "effort", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    with open_bag(bag_dir) as bag:
        fig = bag_cli.make_figure(bag, "/joint_states", ["position", "effort"])
        js = bag.joint_states()
        axes = fig.axes
        assert len(axes) == 2
        for ax, values in zip(axes, (js.position, js.effort)):
            lines = ax.get_lines()
            assert [ln.get_label() for ln in lines] == [f"{ax.get_ylabel()}[{n}]" for n in js.names]
            for j, ln in enumerate(lines):
                assert np.array_equal(ln.get_xdata(), js.t)
                assert np.array_equal(ln.get_ydata(), values[:, j])
        assert axes[-1].get_xlabel() == "header stamp [s]"


def test_plot_nested_field_and_errors(bag_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f.png"
    assert bag_cli.main(["plot", str(bag_dir), "collision/wrench", "wrench.force.z", "-o", str(out),
                         "--x", "receive"]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert bag_cli.main(["plot", str(bag_dir), "/chatter", "data", "-o", str(out)]) == 1
    assert "not numeric" in capsys.readouterr().err
    assert bag_cli.main(["plot", str(bag_dir), "/joint_states", "position"]) == 2  # -o is required


def test_record_needs_topics_or_all(capsys: pytest.CaptureFixture[str]) -> None:
    assert bag_cli.main(["record"]) == 2
    assert "give topics to record or -a/--all" in capsys.readouterr().err
    assert bag_cli.main(["record", "-a", "/joint_states"]) == 2
    assert bag_cli.main(["record", "-s", "zip", "/joint_states"]) == 2
