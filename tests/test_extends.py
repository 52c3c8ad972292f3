"""``extends:`` for both network formats, package resources (``bayesarb:paper_bayes``)
and the generator script writing where it is told."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from bayesarb.bayesnet import load_bayesnet
from bayesarb.behaviornet import load_behavior_network
from bayesarb.cli import main
from bayesarb.errors import InputError, ModelError
from bayesarb.resources import is_resource, resolve_model_path

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "framework" / "bayesarb" / "models"
BEHAVIORS = ["follow_light", "go_straight", "turn_left", "turn_right", "wait"]


def write(path: Path, doc: object) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_package_resources_name_the_shipped_models() -> None:
    assert resolve_model_path("bayesarb:paper_bayes") == MODELS / "paper_bayes.yaml"
    assert resolve_model_path("bayesarb:models/paper_bn.yaml") == MODELS / "paper_bn.yaml"
    assert load_bayesnet("bayesarb:paper_bayes").name == "min-cho-avoidance"
    assert not is_resource("C:/models/bn.yaml") and not is_resource("models/bn.yaml")
    with pytest.raises(InputError, match=r"did you mean 'paper_bayes'"):
        resolve_model_path("bayesarb:paper_baye")
    with pytest.raises(InputError, match="no installed package 'no_such_pkg'"):
        resolve_model_path("no_such_pkg:model")


@pytest.mark.parametrize("ref", ["os:paper_bayes", "bayesarb.cli:paper_bayes"])
def test_a_resource_in_a_module_that_is_no_package_is_refused_at_its_key(ref: str, tmp_path: Path,
                                                                         capsys: pytest.CaptureFixture[str]) -> None:
    # an internal error (TypeError: 'os' is not a package), on the command line and at extends:
    package = ref.split(":")[0]
    path = tmp_path / "net.yaml"
    path.write_text(f"extends: '{ref}'\n")
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert f"{path}: extends: package resource '{ref}': '{package}' is a module, not a package" in out, out
    assert main(["infer", ref]) == 2
    assert f"package resource '{ref}': '{package}' is a module, not a package" in capsys.readouterr().err


def test_the_generator_writes_only_where_it_is_told(tmp_path: Path) -> None:
    out = tmp_path / "mine.yaml"
    script = MODELS / "build_paper_bayes.py"
    before = (MODELS / "paper_bayes.yaml").stat().st_mtime_ns
    subprocess.run([sys.executable, str(script), str(out)], check=True)
    assert out.read_text() == (MODELS / "paper_bayes.yaml").read_text()  # the shipped file is its output
    assert (MODELS / "paper_bayes.yaml").stat().st_mtime_ns == before
    assert subprocess.run([sys.executable, str(script)], capture_output=True).returncode == 2  # OUT is required


def test_add_states_copies_the_like_state_in_every_cpt(tmp_path: Path) -> None:
    child = write(tmp_path / "child.yaml", {
        "extends": "bayesarb:paper_bayes",
        "add_states": {"previous_behavior": {"wait": "go_straight"}},
    })
    base, model = load_bayesnet("bayesarb:paper_bayes"), load_bayesnet(child)
    assert model.node("previous_behavior").states == (*base.node("previous_behavior").states, "wait")
    # the root's prior: the copied column, renormalised (hand-computed: 6 states, 1/5 each before)
    prior = model.node("previous_behavior").cpt
    assert prior[-1] == pytest.approx(prior[0]) and prior.sum() == pytest.approx(1.0)
    assert prior[0] == pytest.approx(base.node("previous_behavior").cpt[0] / (1 + base.node("previous_behavior").cpt[0]))
    for name in ("left_turn", "right_turn"):
        axis = list(model.node(name).parents).index("previous_behavior")
        k = base.node("previous_behavior").states.index("go_straight")
        new, old = model.node(name).cpt, base.node(name).cpt
        assert new.shape[axis] == old.shape[axis] + 1
        np.testing.assert_array_equal(np.take(new, [-1], axis=axis), np.take(old, [k], axis=axis))
        np.testing.assert_array_equal(np.take(new, range(old.shape[axis]), axis=axis), old)
    assert model.node("go_ahead").cpt.shape == base.node("go_ahead").cpt.shape  # not a child: unchanged


def test_nodes_and_effects_are_replaced_added_and_removed(tmp_path: Path) -> None:
    base = write(tmp_path / "base.yaml", {
        "name": "base",
        "nodes": [{"name": "a", "states": ["x", "y"], "cpt": [0.5, 0.5]},
                  {"name": "b", "states": ["on", "off"], "parents": ["a"], "cpt": [[0.9, 0.1], [0.2, 0.8]]}],
        "effects": [{"node": "b", "behaviors": {"on": "go_straight"}}],
    })
    child = write(tmp_path / "child.yaml", {
        "extends": "base.yaml",  # relative to the extending file
        "nodes": [{"name": "a", "states": ["x", "y"], "cpt": [0.1, 0.9]},
                  {"name": "c", "states": ["yes", "no"], "parents": ["b"], "cpt": [[0.7, 0.3], [0.4, 0.6]]}],
        "effects": [{"node": "b", "behaviors": {"off": "wait"}, "weight": -0.5},
                    {"node": "c", "behaviors": {"yes": "turn_left"}}],
    })
    model = load_bayesnet(child)
    assert model.name == "base" and model.node_names == ["a", "b", "c"]
    assert model.node("a").cpt.tolist() == [0.1, 0.9]
    assert [(e.node, dict(e.behaviors), e.weight) for e in model.effects] == [
        ("b", {"off": "wait"}, -0.5), ("c", {"yes": "turn_left"}, 1.0)]
    dropped = write(tmp_path / "dropped.yaml", {"extends": "child.yaml", "remove_nodes": ["c"],
                                                 "remove_effects": ["b"]})
    model = load_bayesnet(dropped)
    assert model.node_names == ["a", "b"] and model.effects == ()


def test_behavior_network_extends(tmp_path: Path) -> None:
    child = write(tmp_path / "bn.yaml", {
        "extends": "bayesarb:paper_bn",
        "parameters": {"theta": 20},
        "goals": {"stay_calm": 0.5},
        "remove_modules": ["follow_light"],
        "modules": [{"name": "turn_left", "preconditions": ["near_obstacle"], "add": ["avoid_obstacle"]},
                    {"name": "wait", "preconditions": ["near_obstacle"], "add": ["stay_calm"]}],
    })
    spec = load_behavior_network(child, behaviors=BEHAVIORS)
    base = load_behavior_network("bayesarb:paper_bn", behaviors=BEHAVIORS)
    assert spec.module_names == ["go_straight", "turn_left", "turn_right", "wait"]
    assert spec.module("turn_left").preconditions == ("near_obstacle",)
    assert spec.module("turn_right") == base.module("turn_right")
    assert spec.parameters.theta == 20 and spec.parameters.phi == base.parameters.phi
    assert spec.goals == {**base.goals, "stay_calm": 0.5}


CORPUS_BAYES = Path(__file__).parent / "bad_input" / "ok" / "bayes.yaml"


@pytest.mark.parametrize("doc, message", [
    ({"extends": "nope.yaml"}, "the extended file does not exist"),
    ({"extends": "bayesarb:paper_bays"}, "did you mean 'paper_bayes'"),
    ({"extends": "bayesarb:paper_bayes", "add_states": {"previous_behavior": {"wait": "stand"}}},
     "unknown state of node 'previous_behavior' 'stand'"),
    ({"extends": "bayesarb:paper_bayes", "add_states": {"previous_behaviour": {"wait": "none"}}},
     "did you mean 'previous_behavior'"),
    ({"extends": "bayesarb:paper_bayes", "remove_nodes": ["left_tunr"]}, "did you mean 'left_turn'"),
    ({"extends": "bayesarb:paper_bayes", "remove_node": ["left_turn"]}, "unknown key"),
    ({"extends": "bayesarb:paper_bayes", "effects": [{"node": "go_ahead", "behaviors": {"go_straight": "x"},
                                                     "weight": "big"}]}, "finite number"),
    # said at the merged document's key (nodes[1] (left_turn).parents[1], nodes[1] (side).states[2]),
    # which the file does not have, or 'unknown' for a name given twice; true became the state 'True'
    ({"extends": str(CORPUS_BAYES), "remove_nodes": ["side"]},
     "remove_nodes[0]: node 'side' is removed, but node 'left_turn' still has it as a parent"),
    ({"extends": str(CORPUS_BAYES), "remove_effects": ["left_turn", "left_turn"]},
     "remove_effects[1]: 'left_turn' is listed twice (first at [0])"),
    ({"extends": str(CORPUS_BAYES), "add_states": {"side": {" mid": "left"}}},
     "add_states.side. mid: a new state ' mid' has leading or trailing spaces"),
    ({"extends": str(CORPUS_BAYES), "add_states": {"side": {True: "left"}}},
     "add_states.side.True: a new state must be a non-empty string, got True; unquoted true is a boolean"),
])
def test_bad_extensions_name_the_file_and_key(tmp_path: Path, doc: dict, message: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path / "bad.yaml", doc)
    with pytest.raises(ModelError, match=None) as info:
        load_bayesnet(path)
    assert message in str(info.value) and str(path) in str(info.value)
    assert main(["validate", str(path)]) == 2
    assert message in capsys.readouterr().out


def test_an_extension_cycle_is_an_error(tmp_path: Path) -> None:
    write(tmp_path / "a.yaml", {"extends": "b.yaml", "nodes": [{"name": "x", "states": ["s"], "cpt": [1.0]}]})
    write(tmp_path / "b.yaml", {"extends": "a.yaml", "nodes": [{"name": "y", "states": ["s"], "cpt": [1.0]}]})
    with pytest.raises(ModelError, match="cycle"):
        load_bayesnet(tmp_path / "a.yaml")


@pytest.mark.parametrize("case", ["cycle", "self", "missing", "directory", "not a name"])
def test_validate_reports_a_broken_behavior_network_extension_as_such(
        case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """When the base cannot be read, the file's own keys (``parameters``) say it is a
    behavior network: validate used to check it as a Bayesian network and report
    "unknown key(s) ['parameters']" (or, for ``extends: 5``, a scenario's missing keys)."""
    (tmp_path / "folder").mkdir()
    ref = {"cycle": "b.yaml", "self": "a.yaml", "missing": "nope.yaml", "directory": "folder",
           "not a name": 5}[case]
    write(tmp_path / "a.yaml", {"extends": ref, "parameters": {"theta": 40}})
    write(tmp_path / "b.yaml", {"extends": "a.yaml", "parameters": {"theta": 30}})
    assert main(["validate", str(tmp_path / "a.yaml")]) == 2
    out = capsys.readouterr().out
    want = {"cycle": "forms a cycle: ", "self": f"forms a cycle: {tmp_path / 'a.yaml'} -> {tmp_path / 'a.yaml'}",
            "missing": "the extended file does not exist", "directory": "the extended file is a directory, not a file",
            "not a name": "must name a file or a package resource (PACKAGE:NAME), got 5"}[case]
    assert f"{tmp_path / 'a.yaml'}: extends: " in out and want in out, out
    assert "unknown key" not in out and "required key" not in out and "extends: extends:" not in out


def test_the_shared_model_is_reloaded_when_a_file_it_extends_changes(tmp_path: Path) -> None:
    """shared_bayesnet parses a file once while it is unchanged; a change to the file it
    extends (or the parent's parent) is a change too."""
    import os

    from bayesarb.bayesnet import shared_bayesnet

    def put(path: Path, text: str, when: int) -> None:
        path.write_text(text)
        os.utime(path, ns=(when, when))

    root, parent, child = tmp_path / "root.yaml", tmp_path / "parent.yaml", tmp_path / "child.yaml"
    put(root, "nodes:\n  - {name: a, states: [x, y], cpt: [0.2, 0.8]}\n", 10**18)
    put(parent, "extends: root.yaml\nnodes:\n  - {name: b, states: [u, v], parents: [a], cpt: [[0.5, 0.5], [0.1, 0.9]]}\n", 10**18)
    put(child, "extends: parent.yaml\nnodes: []\n", 10**18)
    first = shared_bayesnet(child)
    assert shared_bayesnet(child) is first
    assert np.allclose(first.node("a").cpt, [0.2, 0.8])
    # same size, new content and time: the grandparent's prior changes
    put(root, "nodes:\n  - {name: a, states: [x, y], cpt: [0.7, 0.3]}\n", 10**18 + 10**9)
    second = shared_bayesnet(child)
    assert second is not first
    assert np.allclose(second.node("a").cpt, [0.7, 0.3])
    put(parent, "extends: root.yaml\nnodes:\n  - {name: b, states: [u, v], parents: [a], cpt: [[0.5, 0.5], [0.3, 0.7]]}\n", 10**18 + 2 * 10**9)
    third = shared_bayesnet(child)
    assert np.allclose(third.node("b").cpt, [[0.5, 0.5], [0.3, 0.7]])
    assert shared_bayesnet(child) is third


def test_a_module_removed_twice_is_named_at_its_index(tmp_path: Path) -> None:
    # the second removal found nothing left and said 'unknown module'
    path = write(tmp_path / "bn.yaml", {"extends": str(CORPUS_BAYES.parent / "bn.yaml"),
                                        "remove_modules": ["turn_left", "turn_left"]})
    with pytest.raises(ModelError) as info:
        load_behavior_network(path, behaviors=BEHAVIORS)
    assert f"{path}: remove_modules[1]: 'turn_left' is listed twice (first at [0])" == str(info.value)
