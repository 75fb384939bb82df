"""rc2_bringup.api (issue 17, A Python API for experiments): the documented example runs, and its
arrays are the bag's messages as rosbags decodes them one by one."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rc2_bringup import api

pytestmark = pytest.mark.integration

DOC = Path(__file__).resolve().parents[2] / "docs" / "experiments.md"


def example_code() -> str:
    """The first python block of docs/experiments.md (the same example as api's docstring)."""
    m = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert m, "docs/experiments.md has no python example"
    return m.group(1)


def test_the_documented_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # the example records into out/pid, relative
    scope: dict[str, object] = {}
    exec(compile(example_code(), str(DOC), "exec"), scope)
    run = scope["run"]
    assert isinstance(run, api.Run) and run.ok
    assert run.bag_dir == tmp_path / "out" / "pid"
    js = run.bag["/joint_states"]

    def stamp(m: Any) -> int:
        return int(m.header.stamp.sec) * 10**9 + int(m.header.stamp.nanosec)

    # a state the simulator published again while it was unanswered (same stamp, same content) is one row
    raw = js.messages
    msgs = [pair for i, pair in enumerate(raw) if i == 0 or stamp(pair[1]) != stamp(raw[i - 1][1])]
    # oracle: rosbags' generic decoding of each message (the reader takes a fast CDR path)
    assert js.position.shape == (len(msgs), 2) and len(js) == len(msgs)
    assert np.array_equal(js.position, np.array([m.position for _t, m in msgs]))
    assert np.array_equal(js.t, np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _t, m in msgs]))
    ref = run.bag["controller/reference"]
    assert np.array_equal(ref.field("position"), np.array([m.position for _t, m in ref.messages]))
    # the run lasted its 1.0 s duration: the last state is stamped 1.0 s (to a step's rounding)
    assert js.t[-1] == pytest.approx(1.0, abs=1e-6)
    run.close()


def test_a_bad_override_is_refused_before_anything_runs(tmp_path: Path) -> None:
    run = api.launch("planar_2r_pid", set={"sim.rate_hz": -1.0}, duration=0.1, record=tmp_path / "bag")
    assert run.returncode == 2 and "'rate_hz' = -1.0 is below its minimum" in run.output
    assert not (tmp_path / "bag").exists()
    with pytest.raises(FileNotFoundError):
        _ = run.bag
