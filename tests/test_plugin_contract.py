"""What ``validate`` and ``run`` check before a run (plugin options, every cross-reference,
the perception's contract), ``--set``, the behavior lifecycle, negative effect weights,
hook discovery and ``--version``."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

import bayesarb
from bayesarb.bayesnet import Effect, Node, BayesianNetwork, compute_bias
from bayesarb.cli import main
from bayesarb.hookspecs import hook_kinds, hook_reference
from bayesarb.interfaces import Behavior, MotorCommand
from bayesarb.plugins import PluginHost, get_host, reset_host
from bayesarb.testing import check_behavior, check_motion, check_perception, check_sensor

BASE: dict[str, Any] = {
    "name": "pen",
    "arena": {"width": 1.0, "height": 1.0},
    "goal": {"x": 0.85, "y": 0.85, "radius": 0.15},
    "robot": {"start": {"x": 0.2, "y": 0.2, "heading": 0.785}},
    "time_limit": 3,
    "controller": {"behavior_network": "bayesarb:paper_bn", "bayesian_network": "bayesarb:paper_bayes"},
}


def scenario(tmp_path: Path, name: str = "s.yaml", **controller: Any) -> Path:
    doc = json.loads(json.dumps(BASE))
    doc["controller"].update(controller)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def validate(capsys: pytest.CaptureFixture[str], *files: Path) -> tuple[int, list[dict[str, Any]]]:
    code = main(["validate", "--json", *map(str, files)])
    return code, json.loads(capsys.readouterr().out)["files"]


def run_err(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str]:
    code = main(argv)
    return code, capsys.readouterr().err


# -- validate checks what run checks ---------------------------------------------------


@pytest.mark.parametrize("controller, where, message", [
    ({"engine_options": {"sample": 3}}, "controller.engine_options.sample", "unknown"),
    ({"engine": "pomegranate", "engine_options": {"max_iter": 0}}, "controller.engine_options.max_iter", ">= 1"),
    ({"perception_params": {"near_thresh": 150}}, "controller.perception_params.near_thresh",
     "did you mean 'near_threshold'"),
    ({"perception_params": {"window": 0}}, "controller.perception_params", "must lie in [1, 1000], got 0"),
    ({"behavior_params": {"turn_left": {"spinn": 0.3}}}, "controller.behavior_params.turn_left.spinn",
     "did you mean 'spin'"),
    ({"behavior_params": {"turn_lefft": {}}}, "controller.behavior_params.turn_lefft", "did you mean 'turn_left'"),
    ({"parameters": {"thetta": 3}}, "controller.parameters.thetta", "did you mean 'theta'"),
])
def test_plugin_options_are_checked_with_their_key_path(tmp_path, capsys, controller, where, message):
    path = scenario(tmp_path, **controller)
    code, results = validate(capsys, path)
    assert code == 2
    err = results[0]["error"]
    assert f"{path}: {where}" in err and message in err, err
    code, err = run_err(capsys, ["run", str(path)])  # run says the same, exit 2, no "internal error"
    assert code == 2 and where in err and "internal error" not in err


def test_an_effect_on_a_misspelt_module_is_refused_by_validate(tmp_path, capsys):
    bayes = tmp_path / "bayes.yaml"
    bayes.write_text(yaml.safe_dump({
        "extends": "bayesarb:paper_bayes",
        "effects": [{"node": "go_ahead", "gate": {"distance_of_obstacles": "approach"},
                     "behaviors": {"go_straight": "wiat"}}]}))
    path = scenario(tmp_path, bayesian_network=str(bayes))
    code, results = validate(capsys, path)
    assert code == 2
    err = results[0]["error"]
    assert str(bayes) in err and "effects[2].behaviors.go_straight" in err and "unknown module" in err and "'wiat'" in err


def test_sensor_and_motion_names_and_options(tmp_path, capsys):
    doc = dict(BASE, sensors={"irr": {"noise": 0.1}})
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    code, results = validate(capsys, path)
    assert code == 2 and "sensors.irr: unknown sensor 'irr' (did you mean 'ir'?)" in results[0]["error"]
    doc = dict(BASE, moving_obstacles=[{"motion": "wander", "params": {"turn_rte": 1}, "start": {"x": 0.8, "y": 0.2}}])
    path.write_text(yaml.safe_dump(doc))
    code, results = validate(capsys, path)
    assert code == 2 and "moving_obstacles[0].params" in results[0]["error"] and "turn_rte" in results[0]["error"]


def test_a_factory_type_error_on_user_options_is_bad_input_not_internal(tmp_path, capsys):
    class Fussy(Behavior):
        name = "fussy"

        def __init__(self, **params: Any) -> None:
            if params:
                raise TypeError(f"unexpected options {sorted(params)}")

        def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
            return MotorCommand(0.0, 0.0)

    item = PluginHost(autoload=False)
    item.register_plugin(type("P", (), {"bayesarb_register_behaviors": bayesarb.hookimpl(
        lambda self, register: register("fussy", Fussy))})(), "fussy")
    built = item.get("behavior", "fussy")
    assert isinstance(built.build(), Fussy)
    with pytest.raises(bayesarb.InputError) as info:
        built.build(options={"x": 1}, file="s.yaml", key_path="controller.behavior_params.fussy")
    assert str(info.value) == "s.yaml: controller.behavior_params.fussy: behavior 'fussy': unexpected options ['x']"


# -- the perception's contract -------------------------------------------------------


def _wait_plugin_host() -> PluginHost:
    class Wait(Behavior):
        name = "wait"

        def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
            return MotorCommand(0.0, 0.0)

    class Plugin:
        @bayesarb.hookimpl
        def bayesarb_register_behaviors(self, register: Any) -> None:
            register("wait", Wait)

    host = PluginHost()
    host.register_plugin(Plugin(), "wait-plugin")
    return host


@pytest.fixture
def wait_host():
    host = _wait_plugin_host()
    reset_host(host)
    yield host
    reset_host(None)


def _wait_models(tmp_path: Path, add_state: bool) -> tuple[Path, Path]:
    bn = tmp_path / "bn.yaml"
    bn.write_text(yaml.safe_dump({"extends": "bayesarb:paper_bn", "modules": [
        {"name": "wait", "preconditions": ["near_obstacle"], "add": ["avoid_obstacle"]}]}))
    bayes = tmp_path / "bayes.yaml"
    doc: dict[str, Any] = {"extends": "bayesarb:paper_bayes"}
    if add_state:
        doc["add_states"] = {"previous_behavior": {"wait": "none"}}
    bayes.write_text(yaml.safe_dump(doc))
    return bn, bayes


def test_a_behavior_the_model_has_no_state_for_is_a_build_error(tmp_path, capsys, wait_host):
    bn, bayes = _wait_models(tmp_path, add_state=False)
    path = scenario(tmp_path, behavior_network=str(bn), bayesian_network=str(bayes),
                    perception_params={"behaviors": ["wait"]})
    code, results = validate(capsys, path)
    assert code == 2
    err = results[0]["error"]
    assert "node 'previous_behavior' has no state 'wait' (module 'wait' runs it)" in err and "add_states" in err


def test_a_behavior_the_perception_cannot_report_is_a_build_error(tmp_path, capsys, wait_host):
    bn, bayes = _wait_models(tmp_path, add_state=True)
    path = scenario(tmp_path, behavior_network=str(bn), bayesian_network=str(bayes))
    code, results = validate(capsys, path)
    assert code == 2
    err = results[0]["error"]
    assert "controller.perception_params" in err and "cannot report behavior 'wait'" in err
    # told about it, the perception reports it, and the whole run builds
    ok = scenario(tmp_path, "ok.yaml", behavior_network=str(bn), bayesian_network=str(bayes),
                  perception_params={"behaviors": ["wait"]})
    code, results = validate(capsys, ok)
    assert code == 0, results
    perception = wait_host.create("perception", "khepera", behaviors=["wait"])
    percept = perception.perceive({"ir": np.zeros(8), "light": np.zeros(8)}, "wait")
    assert percept.evidence.hard["previous_behavior"] == "wait"


def test_evidence_states_in_another_order_are_refused(tmp_path, capsys):
    bayes = tmp_path / "bayes.yaml"
    bayes.write_text(yaml.safe_dump({"extends": "bayesarb:paper_bayes", "nodes": [
        {"name": "distance3", "states": ["far", "near"], "cpt": [0.5, 0.5]}]}))
    code, results = validate(capsys, scenario(tmp_path, bayesian_network=str(bayes)))
    assert code == 2
    err = results[0]["error"]
    assert "node 'distance3' has states ['far', 'near']" in err and "['near', 'far']" in err


def test_a_precondition_no_perception_produces_is_refused(tmp_path, capsys):
    bn = tmp_path / "bn.yaml"
    bn.write_text(yaml.safe_dump({"extends": "bayesarb:paper_bn", "modules": [
        {"name": "turn_left", "preconditions": ["near_obstacle", "shade_aera"], "add": ["avoid_obstacle"]}]}))
    code, results = validate(capsys, scenario(tmp_path, behavior_network=str(bn)))
    assert code == 2
    err = results[0]["error"]
    assert "modules[2].preconditions[1]" in err and "'shade_aera'" in err and "did you mean 'shade_area'" in err


# -- lifecycle -----------------------------------------------------------------------


def test_behaviors_get_reset_selected_and_deselected(tmp_path):
    from bayesarb.control import Controller
    from bayesarb.scenario import load_scenario

    # a cylinder on the way to the light: the robot turns, goes on, follows the light
    s = load_scenario(scenario(tmp_path), ["time_limit=20", "static_obstacles.positions=[[0.45, 0.45]]",
                                           "static_obstacles.radius=0.04"])
    controller = Controller(s, arm="proposed")
    calls: list[tuple[str, str]] = []
    for module, behavior in controller.behaviors.items():
        for hook in ("reset", "on_selected", "on_deselected"):
            setattr(behavior, hook, (lambda m, h: lambda: calls.append((m, h)))(module, hook))
    rows: list[dict[str, Any]] = []
    controller.run(0, on_tick=rows.append)
    controller.close()
    resets = [c for c in calls if c[1] == "reset"]
    assert sorted(resets) == sorted((m, "reset") for m in controller.behaviors)
    assert calls[:len(resets)] == resets  # before anything else
    # from the trace: each change of the running module is one deselect then one select
    want: list[tuple[str, str]] = []
    running = None
    for row in rows:
        if row["running"] != running:
            if running is not None:
                want.append((running, "on_deselected"))
            want.append((row["running"], "on_selected"))
            running = row["running"]
    assert calls[len(resets):] == want and len(want) >= 2


# -- negative bias ---------------------------------------------------------------------


def test_effect_weights_scale_and_negative_ones_suppress():
    a = Node("a", ("x", "y"), (), np.array([0.5, 0.5]))
    model = BayesianNetwork([a], effects=[
        Effect("a", (), {"x": "m1"}, 1.0), Effect("a", (), {"x": "m1"}, 0.5),
        Effect("a", (), {"x": "m2"}, -1.0), Effect("a", (), {"x": "m2"}, -0.25), Effect("a", (), {"x": "m3"}, 2.0),
        Effect("a", (), {"x": "m3"}, -0.5)])
    bias, _ = compute_bias(model, {"a": np.array([0.9, 0.1])}, 30.0, ["m1", "m2", "m3", "m4"])
    # the largest boost plus the deepest suppression, each once
    assert bias == {"m1": 30.0, "m2": -30.0, "m3": 60.0 - 15.0, "m4": 0.0}


# -- discovery ---------------------------------------------------------------------------


def test_plugins_hooks_lists_every_hook(capsys):
    assert main(["plugins", "--hooks"]) == 0
    out = capsys.readouterr().out
    for hook in hook_kinds():
        spec = getattr(bayesarb.hookspecs, hook)
        assert f"{hook}(register: " in out
        assert (spec.__doc__ or "").strip().splitlines()[0] in out
    assert main(["plugins", "--hooks", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [h["hook"] for h in doc["hooks"]] == list(hook_kinds()) == [h["hook"] for h in hook_reference()]


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"bayesarb {bayesarb.__version__}"


def test_a_misspelt_hook_gets_did_you_mean():
    class Plugin:
        @bayesarb.hookimpl
        def bayesarb_register_behavior(self, register: Any) -> None:  # no "s"
            pass

    host = PluginHost(autoload=False)
    host.register_plugin(Plugin(), "typo")
    assert len(host.problems) == 1
    assert "'bayesarb_register_behavior' is not a bayesarb hook (did you mean 'bayesarb_register_behaviors'" \
        in host.problems[0].message


# -- --set -----------------------------------------------------------------------------


def test_set_overrides_any_scenario_key(tmp_path, capsys):
    path = scenario(tmp_path)
    assert main(["run", str(path), "--json", "--set", "time_limit=1.5", "--set", "robot.start.heading=0",
                 "--set", "controller.engine_options={cache: false}"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["time_s"] <= 1.5 + 1e-9 and summary["outcome"] == "timeout"
    from bayesarb.scenario import load_scenario

    s = load_scenario(path, ["moving_obstacles=[{motion: still, start: {x: 0.5, y: 0.5}}]",
                             "moving_obstacles[0].speed=0.0", "noise=0.2"])
    assert s.moving_obstacles[0].motion == "still" and s.noise == 0.2 and s.moving_obstacles[0].speed == 0.0


@pytest.mark.parametrize("item, message", [
    ("noise", "expected KEY.PATH=VALUE"),
    ("noise=2", "noise: Input should be less than or equal to 1"),
    ("robot.start.heading.x=1", "robot.start.heading: --set robot.start.heading.x: robot.start.heading is a float"),
    ("moving_obstacles[3].speed=1", "index 3 is out of range"),
    ("controller.engine=exakt", "did you mean 'exact'"),
    ("goal.x=[1", "not valid YAML"),
])
def test_bad_set_items_are_exit_2(tmp_path, capsys, item, message):
    path = scenario(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc["moving_obstacles"] = []
    path.write_text(yaml.safe_dump(doc))
    code, err = run_err(capsys, ["run", str(path), "--set", item])
    assert code == 2 and message in err, err


# -- the item checks over every installed item ------------------------------------------


PARAMS = {("motion", "waypoints"): {"points": [[0.2, 0.2], [0.8, 0.8]]}}


@pytest.mark.parametrize("kind, check", [("behavior", check_behavior), ("sensor", check_sensor),
                                         ("perception", check_perception), ("motion", check_motion)])
def test_every_installed_item_passes_its_check(kind, check):
    host = get_host()
    names = host.names(kind)
    assert names
    for name in names:
        check(host.get(kind, name).factory, params=PARAMS.get((kind, name)))


def test_set_works_on_compare_and_explain(tmp_path, capsys):
    path = scenario(tmp_path)
    assert main(["compare", str(path), "--trials", "1", "--jobs", "1", "--no-progress", "--json",
                 "--set", "time_limit=1.0"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["arms"]["proposed"]["timeout_rate"] == 1.0  # 1 s is too short to reach the light
    assert main(["explain", str(path), "--tick", "3", "--json", "--set", "robot.start.heading=3.9"]) == 0
    explained = json.loads(capsys.readouterr().out)
    assert explained["tick"] == 3
    code, err = run_err(capsys, ["explain", str(path), "--set", "controller.dynamics=maess"])
    assert code == 2 and "did you mean 'maes'" in err


def test_bias_without_report_and_the_nodes_it_reads():
    a = Node("a", ("x", "y"), (), np.array([0.5, 0.5]))
    g = Node("g", ("on", "off"), (), np.array([0.5, 0.5]))
    b = Node("b", ("x", "y"), ("a",), np.array([[0.5, 0.5], [0.5, 0.5]]))
    model = BayesianNetwork([g, a, b], effects=[Effect("b", (("g", "on"),), {"x": "m1"}, 1.0),
                                                Effect("a", (("g", "on"),), {"y": "m2"}, 1.0)])
    from bayesarb.bias import bias_nodes

    assert bias_nodes(model) == ("g", "a", "b")  # effect and gate nodes, in the network's order
    for gate in ([0.8, 0.2], [0.2, 0.8]):
        post = {"g": np.array(gate), "a": np.array([0.3, 0.7]), "b": np.array([0.6, 0.4])}
        bias, report = compute_bias(model, post, 30.0, ["m1", "m2"])
        lean, none = compute_bias(model, post, 30.0, ["m1", "m2"], report=False)
        assert lean == bias and none == [] and len(report) == 2
        assert bias == ({"m1": 30.0, "m2": 30.0} if gate[0] > gate[1] else {"m1": 0.0, "m2": 0.0})
