"""The course atlas (docs/course_atlas.yaml, ``rc2 course``): every entry points to importable code, an
existing test function and (if given) an existing scenario; the checker itself catches broken entries;
queries by equation find entries that cite a range.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rc2_bringup import course_cli as cc


def test_every_atlas_entry_points_to_code_and_a_test_that_exist() -> None:
    entries = cc.load_atlas()
    assert len(entries) >= 100  # the atlas holds the course, not a sample of it
    assert cc.check(entries) == []
    assert {e.seed for e in entries} == {"001", "002", "003"}


def test_checker_flags_missing_code_test_and_scenario(tmp_path: Path) -> None:
    """A checker that never complains would make the test above meaningless."""
    bad = [cc.Entry("002 eq. (87)", "t", "rc2_control.laws.tracking.NoSuchLaw", "tests/unit/test_laws.py::test_nope",
                    "config/scenarios/none.yaml"),
           cc.Entry("002 eq. (87)", "t", "no_such_package.mod", "tests/unit/missing.py::test_x")]
    problems = cc.check(bad)
    assert len(problems) == 5, problems
    atlas = tmp_path / "atlas.yaml"
    atlas.write_text("entries:\n- {item: 'eq. 87', title: t, code: c, test: t}\n")
    with pytest.raises(cc.AtlasError, match="is not like"):
        cc.load_atlas(atlas)
    atlas.write_text("entries:\n- {item: '002 eq. (87)', title: t, code: c}\n")
    with pytest.raises(cc.AtlasError, match="missing"):
        cc.load_atlas(atlas)


def test_queries_by_equation_section_and_word(capsys: pytest.CaptureFixture[str]) -> None:
    e = cc.Entry("002 eqs. (84)-(91)", "tracking", "rc2_control.laws.tracking", "tests/unit/test_laws.py::test_x")
    assert cc.matches(e, "002 eq. (86)") and not cc.matches(e, "002 eq. (92)") and not cc.matches(e, "003 eq. (86)")
    s = cc.Entry("002 §5.9.2", "S prime", "rc2_control.dynamics_extras", "tests/unit/test_laws.py::test_x")
    assert cc.matches(s, "002 §5.9") and cc.matches(s, "002 §5") and not cc.matches(s, "002 §5.1")
    assert cc.matches(s, "prime") and cc.matches(s, "dynamics_EXTRAS")
    assert cc.main(["002 eq. (87)"]) == 0
    out = capsys.readouterr().out
    assert "rc2_control.laws.tracking.ComputedTorque" in out and "rc2 launch config/scenarios/" in out
    assert cc.main(["no such thing at all"]) == 1
