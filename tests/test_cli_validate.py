"""``bayesarb validate``: kinds, OK/error per file, exit codes, JSON, scenario checks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from bayesarb.resources import resolve_model_path

from bayesarb.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "scenarios" / "examples"
SCENARIO = ROOT / "scenarios" / "static_only.yaml"


def validate_json(capsys, *files: object) -> tuple[int, list[dict]]:
    rc = main(["validate", *map(str, files), "--json"])
    return rc, json.loads(capsys.readouterr().out)["files"]


def test_shipped_example_networks_are_valid(capsys):
    files = [EXAMPLES / n for n in ("sprinkler.yaml", "asia.yaml", "avoid_moving_obstacles.yaml")]
    rc, results = validate_json(capsys, *files)
    assert rc == 0
    assert [r["kind"] for r in results] == ["bayesian_network"] * 3
    assert all(r["ok"] and r["error"] is None for r in results)
    assert main(["validate", *map(str, files)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all(line.startswith("OK") for line in lines)


def test_one_bad_file_gives_exit_2_and_a_message_per_file(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("nodes:\n  - name: a\n    states: [x, y]\n    cpt: [0.5, 0.6]\n")
    missing = tmp_path / "missing.yaml"
    rc, results = validate_json(capsys, EXAMPLES / "sprinkler.yaml", bad, missing)
    assert rc == 2
    assert [r["ok"] for r in results] == [True, False, False]
    assert results[1]["kind"] == "bayesian_network"
    assert "bad.yaml: nodes[0] (a).cpt" in results[1]["error"] and "sums to 1.1" in results[1]["error"]
    assert results[2]["kind"] is None and "file not found" in results[2]["error"]
    assert main(["validate", str(bad), str(missing)]) == 2
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and all(line.startswith("FAIL") for line in out)
    assert str(missing) in out[1]


def test_a_sweep_file_is_checked_as_a_sweep(capsys, tmp_path):
    # it was read as a scenario: "goal: required key is missing (and 6 more problem(s))"
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"scenario: {ROOT / 'scenarios' / 'head_on.yaml'}\ntrials: 2\ngrid: {{noise: [0.1, 2.0]}}\n")
    assert main(["validate", str(sweep)]) == 2
    out = capsys.readouterr().out
    assert f"FAIL  {sweep}: grid.noise: point 1 (noise = 2)" in out and "goal" not in out, out
    sweep.write_text(sweep.read_text().replace("2.0]", "0.2]"))
    assert main(["validate", "--json", str(sweep)]) == 0
    assert json.loads(capsys.readouterr().out)["files"][0]["kind"] == "sweep"


def test_an_evidence_sequence_is_checked_for_its_shape(capsys, tmp_path):
    # the shipped tracker_sequence.yaml failed validate ("a scenario must be a mapping, got list")
    rc, results = validate_json(capsys, EXAMPLES / "tracker_sequence.yaml")
    assert rc == 0 and results[0]["kind"] == "evidence_sequence" and results[0]["ok"]
    bad = tmp_path / "seq.yaml"
    bad.write_text("- {seen: 'yes'}\n- {}\n- {seen: 5}\n")
    rc, results = validate_json(capsys, bad)
    assert rc == 2 and results[0]["kind"] == "evidence_sequence"
    assert "seq.yaml: [2].seen: must be a state name or a list of likelihoods, got 5" in results[0]["error"]
    # given where a scenario or a network is expected, it is named as what it is
    assert main(["run", str(EXAMPLES / "tracker_sequence.yaml")]) == 2
    assert "is an evidence sequence, not a scenario ('bayesarb infer NETWORK --sequence FILE'" in \
        capsys.readouterr().err
    assert main(["infer", str(EXAMPLES / "tracker_sequence.yaml")]) == 2
    assert "is an evidence sequence, not a Bayesian network" in capsys.readouterr().err


def test_behavior_network_kind(capsys, tmp_path):
    doc = {"name": "tiny", "parameters": {"phi": 20, "gamma": 70, "delta": 50, "pi": 20, "theta": 45, "xi": 30},
           "goals": {"done": 1.0}, "modules": [{"name": "work", "preconditions": [], "add": ["done"]}]}
    good = tmp_path / "bn.yaml"
    good.write_text(yaml.safe_dump(doc))
    doc["modules"][0]["ad"] = ["done"]
    bad = tmp_path / "bn_bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    rc, results = validate_json(capsys, good, bad)
    assert [r["kind"] for r in results] == ["behavior_network"] * 2
    assert results[1]["ok"] is False and "bn_bad.yaml" in results[1]["error"]
    assert rc == 2


def test_behavior_network_warnings_are_printed_and_do_not_fail_the_file(capsys, tmp_path):
    doc = {"goals": {"done": 1.0, "nowhere": 1.0}, "protected_goals": ["done", "safe"],
           "modules": [{"name": "work", "behavior": "go_straight", "preconditions": [], "add": ["done"]},
                       {"name": "undo", "behavior": "wait", "preconditions": [], "add": ["idle"],
                        "delete": ["done"]}]}
    net = tmp_path / "bn.yaml"
    net.write_text(yaml.safe_dump(doc))
    rc, results = validate_json(capsys, net)
    assert rc == 0 and results[0]["ok"]
    assert results[0]["warnings"] == [
        f"{net}: goals.nowhere: no module has 'nowhere' in its add list, so no module can achieve this goal",
        f"{net}: protected_goals[1]: no module has 'safe' in its delete list, so protecting it takes activation "
        "from no module"]
    assert main(["validate", str(net)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("OK") and len(out.splitlines()) == 1
    assert err.splitlines() == [f"bayesarb validate: warning: {w}" for w in results[0]["warnings"]]
    # a scenario's network: each warning once, though every arm builds the network again
    path = _scenario_copy(tmp_path, behavior_network=str(net), bayesian_network=None)
    doc = yaml.safe_load(path.read_text())
    doc["arms"] = {"calm": {"bias": False, "parameters": {"theta": 40}}}
    path.write_text(yaml.safe_dump(doc))
    expected = results[0]["warnings"]
    rc, results = validate_json(capsys, path)
    assert rc == 0 and results[0]["warnings"] == expected


def test_a_module_named_twice_in_an_expected_behaviors_list_is_refused(capsys, tmp_path):
    path = _scenario_copy(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc["expect"] = {"behaviors_present": ["go_straight", "go_straight"]}
    path.write_text(yaml.safe_dump(doc))
    rc, results = validate_json(capsys, path)
    assert rc == 2 and "expect.behaviors_present[1]: module 'go_straight' is listed twice" in results[0]["error"]


@pytest.mark.parametrize("module, ok", [("back_away", True), ("bakc_away", False)])
def test_expected_behaviors_are_modules_of_the_expected_arms_network(module: str, ok: bool, capsys,
                                                                     tmp_path: Path) -> None:
    # the modules were checked against the scenario's own network whatever arm was built:
    # an expectation about the motion arm's back_away made every other arm's run and
    # validate fail, and a typo in it was never caught against the motion network
    from bayesarb.cli import main

    path = _scenario_copy(tmp_path)
    doc = yaml.safe_load(path.read_text())
    doc["expect"] = {"arm": "motion-nowalls", "seeds": [1], "behaviors_present": [module]}
    path.write_text(yaml.safe_dump(doc))
    rc, results = validate_json(capsys, path)
    if ok:
        assert rc == 0 and results[0]["ok"], results
        assert main(["run", str(path), "--arm", "proposed", "--seed", "1"]) == 0  # another arm: not its business
        capsys.readouterr()
    else:
        assert rc == 2
        assert "expect.behaviors_present[0]: unknown module (of " in results[0]["error"]
        assert "motion_bn.yaml) 'bakc_away' (did you mean 'back_away'?)" in results[0]["error"]


def _scenario_copy(tmp_path: Path, **controller: object) -> Path:
    if not SCENARIO.is_file():
        pytest.skip("no shipped scenario to start from")
    doc = yaml.safe_load(SCENARIO.read_text())
    for key in ("behavior_network", "bayesian_network"):
        if doc["controller"].get(key):
            doc["controller"][key] = str(resolve_model_path(doc["controller"][key], SCENARIO.parent).resolve())
    doc["controller"].update(controller)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_scenario_kind_and_plugin_names(capsys, tmp_path):
    good = _scenario_copy(tmp_path)
    rc, results = validate_json(capsys, good)
    assert results[0]["kind"] == "scenario"
    assert rc == 0, results
    typo = _scenario_copy(tmp_path, engine="exakt")
    rc, results = validate_json(capsys, typo)
    assert rc == 2
    assert "controller.engine: unknown engine 'exakt' (did you mean 'exact'?)" in results[0]["error"]


def test_scenario_with_a_broken_network(capsys, tmp_path):
    net = tmp_path / "net.yaml"
    net.write_text("nodes:\n  - name: a\n    states: [x, x]\n    cpt: [0.5, 0.5]\n")
    path = _scenario_copy(tmp_path, bayesian_network=str(net))
    rc, results = validate_json(capsys, path)
    assert rc == 2
    err = results[0]["error"]
    assert "controller.bayesian_network" in err and "duplicate state 'x'" in err and "net.yaml" in err


def test_scenario_schema_error(capsys, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\ngoal: {x: 0.5, y: 0.5}\n")
    rc, results = validate_json(capsys, path)
    assert rc == 2 and results[0]["kind"] == "scenario"
    assert results[0]["error"].startswith(str(path))
