"""rc2_bringup.interaction_plots: clear errors for a bag it cannot plot (the plots themselves are checked on
the scenario bags in tests/integration/test_interaction_scenarios.py)."""

from __future__ import annotations

from pathlib import Path

from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

from rc2_bringup.interaction_plots import main

from .test_bag_io import T0_NS, write_bag


def test_missing_bag_is_a_clear_error(tmp_path: Path, capsys) -> None:
    assert main([str(tmp_path / "nope"), str(tmp_path / "out")]) == 2
    assert "no such bag" in capsys.readouterr().err


def test_bag_without_the_contact_topics_is_a_clear_error(tmp_path: Path, capsys) -> None:
    bag_dir = tmp_path / "bag"
    write_bag(bag_dir, "mcap", {"/chatter": [(T0_NS, String(data="hi"))]})
    assert main([str(bag_dir), str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "/controller/ee_pose" in err and "record" in err
    assert not (tmp_path / "out").exists()
