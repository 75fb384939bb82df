"""Every YAML file in config/ loads through its validator: scenarios through the scenario schema
(including each node's parameter dataclasses), robots through load_robot_spec (style guide, 6)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rc2_bringup.scenario import coerce_parameters, load_scenario
from rc2_core.robots import config_dir, load_robot_spec

CONFIG = config_dir()
ALL_YAML = sorted(p for p in CONFIG.rglob("*.yaml") if p.is_file())


def _id(p: Path) -> str:
    return str(p.relative_to(CONFIG))


def test_config_has_the_first_scenarios():
    names = {p.stem for p in (CONFIG / "scenarios").glob("*.yaml")}
    assert {"planar_2r_free_swing", "planar_2r_gravity_compensation",
            "planar_2r_gravity_compensation_mass_error"} <= names


@pytest.mark.parametrize("path", ALL_YAML, ids=_id)
def test_every_config_yaml_validates(path: Path):
    kind = path.relative_to(CONFIG).parts[0]
    if kind == "scenarios":
        sc = load_scenario(str(path))
        for node in sc.nodes:
            coerce_parameters(node, str(path))  # types, bounds and choices of every node parameter
    elif kind == "robots" and path.parent == CONFIG / "robots":
        spec = load_robot_spec(path.stem)
        assert spec.urdf_path.is_file()
    else:
        pytest.fail(f"{path}: no validator for YAML files in config/{kind}/ (add one to this test)")
