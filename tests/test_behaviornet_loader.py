"""The behavior network loader: validation errors name the file and key path; the link
graph follows the paper's Table 1."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
import yaml

from bayesarb.behaviornet import (BehaviorNetworkSpec, CompetenceModule, LinkGraph, Parameters,
                                  UnachievableGoalWarning, behavior_network_from_dict,
                                  load_behavior_network)
from bayesarb.errors import ModelError, UnknownNameError
from bayesarb.testing.behaviornet import three_module_network

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "examples" / "khepera_bn.yaml"
BEHAVIORS = ["follow_light", "go_straight", "turn_left", "turn_right"]

GOOD = {
    "name": "t",
    "parameters": {"phi": 20, "gamma": 70, "delta": 50, "pi": 20, "theta": 45, "xi": 30},
    "goals": {"g": 1.0},
    "protected_goals": ["p"],
    "modules": [
        {"name": "a", "preconditions": ["p"], "add": ["q"]},
        {"name": "b", "behavior": "bb", "preconditions": ["q"], "add": ["g"], "delete": ["p"]},
    ],
}


def write(tmp_path, doc, name="net.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


def load(tmp_path, doc, behaviors=("a", "bb")):
    return load_behavior_network(write(tmp_path, doc), behaviors=behaviors)


def test_the_shipped_example_loads_and_has_the_figure_links():
    spec = load_behavior_network(EXAMPLE, behaviors=BEHAVIORS)
    assert [m.name for m in spec.modules] == BEHAVIORS
    assert spec.goals == {"reach_goal": 1.0, "avoid_obstacle": 1.0}
    assert spec.parameters == Parameters(phi=20, gamma=70, delta=50, pi=20, theta=45, xi=30)
    links = spec.links
    assert isinstance(links, LinkGraph)
    # Figure 1(b): Follow Light <- Go Straight (it adds near_light), Go Straight <- the turns
    assert ("follow_light", "go_straight", "near_light") in links.links("predecessor")
    assert {("go_straight", "turn_left", "nothing"), ("go_straight", "turn_right", "nothing")} <= set(
        links.links("predecessor"))
    assert ("go_straight", "follow_light", "near_light") in links.links("successor")
    assert ("turn_right", "go_straight", "nothing") in links.links("successor")
    assert set(links.links("conflictor")) == {("turn_left", "turn_right", "near_obstacle"),
                                              ("turn_right", "turn_left", "near_obstacle")}
    assert ("near_light", "follow_light") in links.sensor_links
    assert {("follow_light", "reach_goal"), ("go_straight", "avoid_obstacle")} <= set(links.goal_links)
    assert spec.links is links  # computed once


def test_links_follow_table_1_brute_force():
    spec = three_module_network()
    expected = set()
    for x in spec.modules:
        for y in spec.modules:
            if x.name == y.name:
                continue
            for j in spec.propositions:
                if j in x.preconditions and j in y.add:
                    expected.add(("predecessor", x.name, y.name, j))
                if j in x.add and j in y.preconditions:
                    expected.add(("successor", x.name, y.name, j))
                if j in x.preconditions and j in y.delete:
                    expected.add(("conflictor", x.name, y.name, j))
    got = {(d["kind"], u, v, d["proposition"]) for u, v, d in spec.links.edges(data=True)}
    assert got == expected == {("predecessor", "b", "a", "q"), ("successor", "a", "b", "q"),
                               ("conflictor", "a", "c", "p")}
    # active links at a state (Table 1's truth conditions): with p true a and c run and
    # every link carries; with q true too b runs, q is no longer wanted, and only the
    # conflictor over p is left
    assert set(spec.links.active_links({"p"}, {"a", "c"})) == got
    assert set(spec.links.active_links({"p", "q"}, {"a", "b", "c"})) == {("conflictor", "a", "c", "p")}


def test_api_fields_and_defaults(tmp_path):
    spec = load(tmp_path, GOOD)
    assert isinstance(spec, BehaviorNetworkSpec) and spec.name == "t"
    assert spec.source.endswith("net.yaml")
    assert spec.modules[0] == CompetenceModule("a", "a", ("p",), ("q",), ())  # behavior defaults to name
    assert spec.module("b").behavior == "bb"
    assert spec.protected_goals == ("p",)
    assert spec.propositions == frozenset({"p", "q", "g"})
    assert spec.warnings == ()
    doc = dict(GOOD)
    del doc["parameters"]
    assert load(tmp_path, doc).parameters == Parameters()


def test_with_parameters():
    spec = behavior_network_from_dict(GOOD, behaviors=["a", "bb"])
    links = spec.links
    other = spec.with_parameters(xi=5, theta=10)
    assert other.parameters.xi == 5.0 and other.parameters.theta == 10.0 and other.parameters.phi == 20
    assert spec.parameters.xi == 30  # the original is untouched
    assert other.links is links
    with pytest.raises(UnknownNameError, match="did you mean 'theta'"):
        spec.with_parameters(tehta=3)
    with pytest.raises(ModelError, match="parameters.gamma: must be > 0"):
        spec.with_parameters(gamma=0)


def test_module_lookup_has_did_you_mean():
    spec = behavior_network_from_dict(GOOD, behaviors=["a", "bb"])
    with pytest.raises(UnknownNameError, match="did you mean 'a'"):
        spec.module("aa")


@pytest.mark.parametrize("change,match", [
    (lambda d: d["modules"].append({"name": "a"}), r"modules\[2\]\.name: duplicate module 'a'"),
    (lambda d: d.update(modules=[]), r"modules: must be a non-empty list"),
    (lambda d: d.update(modulse=[]), r"modulse: unknown key 'modulse' \(did you mean 'modules'\?\)"),
    (lambda d: d["modules"][0].update(preconditons=["x"]), r"modules\[0\]\.preconditons: unknown key.*'preconditions'"),
    (lambda d: d["modules"][0].update(add="q"), r"modules\[0\]\.add: must be a list"),
    (lambda d: d["modules"][0].update(add=[3]), r"modules\[0\]\.add\[0\]: proposition must be a non-empty string"),
    (lambda d: d["modules"][0].update(add=["q", "q"]), r"modules\[0\]\.add\[1\]: proposition 'q' is listed twice"),
    (lambda d: d["modules"][0].update(name="a,b"), r"must not contain ','"),
    (lambda d: d["modules"][1].update(behavior="aa"), r"modules\[1\]\.behavior: unknown behavior 'aa' \(did you mean 'a'"),
    (lambda d: d["parameters"].update(phi=-1), r"parameters\.phi: must be >= 0"),
    (lambda d: d["parameters"].update(gamma=0), r"parameters\.gamma: must be > 0"),
    (lambda d: d["parameters"].update(theta=float("inf")), r"parameters\.theta: must be finite"),
    (lambda d: d["parameters"].update(pi="big"), r"parameters\.pi: must be a number"),
    (lambda d: d["parameters"].update(xi=True), r"parameters\.xi: must be a number"),
    (lambda d: d["parameters"].update(xii=1), r"parameters\.xii: unknown parameter 'xii' \(did you mean 'xi'"),
    (lambda d: d["goals"].update(g=-1), r"goals\.g: goal strength must be finite and >= 0"),
    (lambda d: d.update(goals=3), r"goals: must be a mapping"),
    (lambda d: d.update(protected_goals="p"), r"protected_goals: must be a list"),
    (lambda d: d["modules"].append("c"), r"modules\[2\]: a module must be a mapping"),
])
def test_errors_name_file_and_key_path(tmp_path, change, match):
    import copy

    doc = copy.deepcopy(GOOD)
    change(doc)
    with pytest.raises(ModelError, match=match) as info:
        load(tmp_path, doc)
    assert str(info.value).startswith(str(tmp_path / "net.yaml"))


def test_file_level_errors(tmp_path):
    with pytest.raises(ModelError, match="file not found"):
        load_behavior_network(tmp_path / "missing.yaml", behaviors=[])
    with pytest.raises(ModelError, match="must be a mapping"):
        load(tmp_path, "- 1\n- 2\n")
    with pytest.raises(ModelError, match="invalid YAML"):
        load(tmp_path, "modules: [\n")


def test_unachievable_goal_is_a_warning(tmp_path):
    import copy

    doc = copy.deepcopy(GOOD)
    doc["goals"]["nowhere"] = 1.0
    with pytest.warns(UnachievableGoalWarning, match="goals.nowhere: no module has 'nowhere' in its add list"):
        spec = load(tmp_path, doc)
    assert len(spec.warnings) == 1 and "nowhere" in spec.warnings[0]


def test_behavior_check_uses_the_plugin_host_when_not_given(monkeypatch):
    from bayesarb import plugins

    class FakeHost:
        def names(self, kind):
            assert kind == "behavior"
            return ["a"]

    monkeypatch.setattr(plugins, "get_host", lambda: FakeHost())
    with pytest.raises(UnknownNameError, match="unknown behavior 'bb'"):
        behavior_network_from_dict(GOOD)

    class EmptyHost(FakeHost):
        def names(self, kind):
            return []

    monkeypatch.setattr(plugins, "get_host", lambda: EmptyHost())
    assert behavior_network_from_dict(GOOD).module("b").behavior == "bb"  # no behaviors: no check


def test_goals_as_a_list_and_round_trip():
    import copy

    doc = copy.deepcopy(GOOD)
    doc["goals"] = ["g"]
    spec = behavior_network_from_dict(doc, behaviors=["a", "bb"])
    assert spec.goals == {"g": 1.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = behavior_network_from_dict(spec.to_dict(), behaviors=["a", "bb"])
    assert again.modules == spec.modules and again.parameters == spec.parameters


@pytest.mark.parametrize("change, key", [
    (lambda d: d.update(name="t\x1b[2J"), "name"),
    (lambda d: d["modules"][0].update(name="a\tb"), "modules[0].name"),
    (lambda d: d["modules"][0].update(add=["q\x07"]), "modules[0].add[0]"),
    (lambda d: d["goals"].update({"g\x1b": 1.0}), "goals"),
])
def test_a_name_with_a_control_character_is_refused(tmp_path, capsys, change, key) -> None:
    # module, proposition and network names were not checked for control characters
    import copy

    from bayesarb.cli import main

    doc = copy.deepcopy(GOOD)
    for module in doc["modules"]:
        module["behavior"] = "go_straight"  # registered: the names are the file's only fault
    change(doc)
    path = write(tmp_path, doc)
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert f"{path}: {key}" in out and "must not contain a control character (" in out, out
