"""rc2_bringup.launch.monitor_profile: the monitor's announcement profile, for the monitor alone."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rc2_bringup import launch


@pytest.fixture(autouse=True)
def no_profile_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for k in launch.PROFILE_ENVS:
        monkeypatch.delenv(k, raising=False)


def test_profile_is_set_only_while_the_monitor_is_created(tmp_path: Path) -> None:
    with launch.monitor_profile(tmp_path):
        path = Path(os.environ[launch.PROFILE_ENVS[0]])
        assert path.parent == tmp_path and "<leaseAnnouncement>" in path.read_text()
    assert launch.PROFILE_ENVS[0] not in os.environ  # the nodes started afterwards inherit none


@pytest.mark.parametrize("var", launch.PROFILE_ENVS)
def test_a_users_profile_is_left_alone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, var: str) -> None:
    monkeypatch.setenv(var, "/etc/my_profile.xml")
    with launch.monitor_profile(tmp_path):
        assert os.environ[var] == "/etc/my_profile.xml"
        assert not list(tmp_path.iterdir())
    assert os.environ[var] == "/etc/my_profile.xml"
