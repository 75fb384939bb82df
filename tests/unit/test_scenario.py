"""Scenario schema: validation errors name file, key and reason; overrides; parameter files
(issue 3, Orchestrator: "Invalid scenario ... fails before any process starts")."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rc2_bringup.scenario import (
    NodeSpec,
    ScenarioError,
    apply_overrides,
    coerce_parameters,
    expected_joint_state_subscribers,
    launch_parameters,
    load_scenario,
    params_file_text,
    parse_scenario,
    parse_set,
)

GOOD = {
    "robot": "planar_2r",
    "duration": 5.0,
    "record": ["/joint_states"],
    "nodes": [
        {"module": "sim", "name": "sim", "parameters": {"initial_position": [0, 0.5], "rate_hz": 500}},
        {"module": "controller", "name": "controller", "parameters": {"law": "zero"}, "required": True},
    ],
}


def parse(data: dict, **kw) -> object:
    return parse_scenario(data, "s.yaml", **kw)


def with_(**changes) -> dict:
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    data.update(changes)
    return data


def test_good_scenario_parses_with_defaults():
    sc = parse(GOOD)
    assert sc.robot == "planar_2r" and sc.duration == 5.0 and sc.record == ("/joint_states",)
    sim, ctl = sc.nodes
    assert sim.python_module == "rc2_sim.nodes.sim_node" and not sim.required
    assert ctl.required and ctl.joint_states_subscriber and not sim.joint_states_subscriber
    assert sim.parameters["initial_position"] == [0.0, 0.5]  # float list: every element a float
    assert isinstance(sim.parameters["initial_position"][0], float)
    assert sim.respawn is False and sim.respawn_delay == 1.0 and sim.respawn_max_retries == 3
    assert sc.storage == "mcap" and sc.sigint_timeout_s == 5.0 and sc.sigterm_timeout_s == 3.0


@pytest.mark.parametrize(("data", "key", "reason"), [
    (with_(colour="red"), "colour", "unknown key"),
    ({k: v for k, v in GOOD.items() if k != "robot"}, "robot", "missing"),
    (with_(robot="r2d2"), "robot", "unknown robot 'r2d2'"),
    (with_(robot=3), "robot", "expected a non-empty string"),
    ({k: v for k, v in GOOD.items() if k != "duration"}, "duration", "missing"),
    (with_(duration="5 s"), "duration", "expected a finite number"),
    (with_(duration=0), "duration", "must be > 0.0"),
    (with_(duration=True), "duration", "expected a finite number"),
    (with_(record="some"), "record", "expected 'all', 'none' or a non-empty list"),
    (with_(storage="zip"), "storage", "must be one of ['mcap', 'sqlite3']"),
    (with_(nodes=[]), "nodes", "non-empty list"),
    (with_(nodes=[{"name": "x"}]), "nodes[0].module", "missing"),
    (with_(nodes=[{"module": "teleporter"}]), "nodes[0].module", "unknown node module 'teleporter'"),
    (with_(nodes=[{"module": "sim", "colour": 1}]), "nodes[0].colour", "unknown key"),
    (with_(nodes=[{"module": "sim", "required": "yes"}]), "nodes[0].required", "expected true or false"),
    (with_(nodes=[{"module": "sim", "respawn_delay": -1}]), "nodes[0].respawn_delay", "must be >= 0.0"),
    (with_(nodes=[{"module": "sim", "name": "9lives"}]), "nodes[0].name", "not a valid ROS node name"),
    (with_(nodes=[{"module": "sim"}, {"module": "sim"}]), "nodes[1].name", "duplicate node name /sim"),
    (with_(nodes=[{"module": "sim", "parameters": {"x": [1, "a"]}}]), "nodes[0].parameters.x", "list mixes types"),
    (with_(nodes=[{"module": "sim", "parameters": {"x": None}}]), "nodes[0].parameters.x", "unsupported parameter"),
    (with_(nodes=[{"module": "recorder"}]), "nodes[0].module", "added by the launcher"),
])
def test_invalid_scenarios_name_file_key_and_reason(data, key, reason):
    with pytest.raises(ScenarioError) as err:
        parse(data)
    msg = str(err.value)
    assert msg.startswith(f"s.yaml: key '{key}': "), msg
    assert reason in msg, msg


def test_nested_parameters_flatten_to_dotted_names():
    data = with_(nodes=[{"module": "controller", "parameters": {"gains": {"kp": [1.0, 2.0]}, "law": "pd"}}])
    assert parse(data).nodes[0].parameters == {"gains.kp": [1.0, 2.0], "law": "pd"}


def test_parse_set_yaml_values():
    assert parse_set("controller.law=pd") == ("controller", "law", "pd")
    assert parse_set("controller.gains.kp=[10, 20.5]") == ("controller", "gains.kp", [10, 20.5])
    assert parse_set("sim.lockstep=false") == ("sim", "lockstep", False)
    for bad in ("controller", "law=pd", ".law=1", "controller.=1"):
        with pytest.raises(ScenarioError, match=r"expected NODE\.PARAM=VALUE"):
            parse_set(bad)


def test_apply_overrides_copies_and_validates():
    sc = parse(GOOD)
    out = apply_overrides(sc, ["sim.rate_hz=250.0", "controller.gains.kp=[1, 2.5]"], duration=2.0)
    assert out.duration == 2.0 and out.node("sim").parameters["rate_hz"] == 250.0
    assert out.node("controller").parameters["gains.kp"] == [1.0, 2.5]
    assert sc.duration == 5.0 and sc.node("sim").parameters["rate_hz"] == 500  # original untouched
    with pytest.raises(ScenarioError, match="no node named 'ghost'"):
        apply_overrides(sc, ["ghost.x=1"])
    with pytest.raises(ScenarioError, match=r"key '--duration': must be > 0\.0"):
        apply_overrides(sc, [], duration=-1.0)


def test_coerce_against_the_node_dataclasses():
    sim = NodeSpec(module="sim", name="sim", parameters={"rate_hz": 500, "initial_position": [0, 1],
                                                         "viscous_friction": []})
    out = coerce_parameters(sim, "s.yaml")
    assert out == {"rate_hz": 500.0, "initial_position": [0.0, 1.0]}  # empty list: node default
    assert isinstance(out["rate_hz"], float)
    for params, key, reason in [
        ({"rate_hz": "fast"}, "sim.parameters.rate_hz", "expected a finite number"),
        ({"lockstep": 1}, "sim.parameters.lockstep", "expected true or false"),
        ({"rate_hz": -5.0}, "sim.parameters", "'rate_hz' = -5.0 is below its minimum"),
        ({"safe_behaviour": "dance"}, "sim.parameters", "'safe_behaviour' = 'dance' is not one of"),
    ]:
        with pytest.raises(ScenarioError) as err:
            coerce_parameters(NodeSpec(module="sim", name="sim", parameters=params), "s.yaml")
        assert str(err.value).startswith(f"s.yaml: key '{key}': ") and reason in str(err.value), str(err.value)
    ctl = NodeSpec(module="controller", name="c", parameters={"law": "no_such_law"})
    with pytest.raises(ScenarioError, match=r"key 'c\.parameters\.law': unknown law 'no_such_law'"):
        coerce_parameters(ctl, "s.yaml")
    # undeclared parameters pass (ROS ignores them) with a warning naming them
    warnings: list[str] = []
    typo = NodeSpec(module="sim", name="sim", parameters={"rate_hz_typo": 1.0})
    assert coerce_parameters(typo, "s.yaml", warnings=warnings) == {"rate_hz_typo": 1.0}
    assert warnings == ["s.yaml: key 'sim.parameters.rate_hz_typo': not declared by rc2_sim.nodes.sim_node, ignored"]


def test_launch_parameters_add_robot_and_expected_subscribers():
    sc = parse(GOOD)
    assert expected_joint_state_subscribers(sc) == 1  # the controller
    p = launch_parameters(sc, sc.node("sim"), n_recorded_subscribers=1)
    assert p["robot"] == "planar_2r" and p["expected_subscribers"] == 2
    explicit = parse(with_(nodes=[{"module": "sim", "parameters": {"expected_subscribers": 5, "robot": "pendulum"}}]))
    p = launch_parameters(explicit, explicit.nodes[0], 1)
    assert p["expected_subscribers"] == 5 and p["robot"] == "pendulum"


def test_launch_parameters_make_the_sim_stop_at_the_duration():
    sc = parse(with_())
    p = launch_parameters(sc, sc.node("sim"), n_recorded_subscribers=1)
    assert p["max_time_s"] == sc.duration and p["at_max_time"] == "idle"
    explicit = parse(with_(nodes=[{"module": "sim", "parameters": {"max_time_s": 0.5}}]))
    assert launch_parameters(explicit, explicit.nodes[0], 1)["max_time_s"] == 0.5


def test_params_file_is_ros2_format():
    text = params_file_text("/**", {"rate_hz": 500.0, "initial_position": [0.0, 1.0], "law": "pd"})
    assert yaml.safe_load(text) == {"/**": {"ros__parameters": {"rate_hz": 500.0, "initial_position": [0.0, 1.0],
                                                                 "law": "pd"}}}


def test_load_by_name_and_by_path(tmp_path: Path):
    sc = load_scenario("planar_2r_free_swing")
    assert sc.robot == "planar_2r" and sc.name == "planar_2r_free_swing"
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(GOOD))
    assert load_scenario(str(path)).path == str(path.resolve())
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'"):
        load_scenario("nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(str(bad))
