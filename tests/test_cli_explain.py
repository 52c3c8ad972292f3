"""``bayesarb explain`` on synthetic trace rows."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from test_experiment_fakes import FakeController, fake_factory, write_fake_scenario

from bayesarb import experiment
from bayesarb.cli import main
from bayesarb.commands.explain import explain_row, format_explanation


@pytest.fixture()
def scenario_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(experiment, "_default_factory", fake_factory)
    return write_fake_scenario(tmp_path)


def _explain(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["explain", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _fake_rows(path: Path, arm: str = "proposed", seed: int = 11) -> list[dict[str, Any]]:
    from bayesarb.scenario import load_scenario

    return FakeController(load_scenario(path), arm).run(seed, trace=True).trace


def test_default_tick_is_the_first_avoidance(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _explain(capsys, str(scenario_file), "--json")
    assert code == 0
    doc = json.loads(out)
    rows = _fake_rows(scenario_file)
    first = next(r for r in rows if r["selected"] in ("turn_left", "turn_right") and "near_obstacle" in r["propositions"])
    assert doc["tick"] == first["tick"] == 15 and doc["selected"] == "turn_left"
    assert doc["seed"] == 11 and doc["arm"] == "proposed" and "first avoidance" in doc["chosen_by"]
    # every module's components come straight from the record
    for m in doc["modules"]:
        assert m["components"] == first["record"]["components"][m["name"]]
        assert m["executable"] == first["record"]["executable"][m["name"]]
        assert m["reaches_theta"] == (m["executable"] and m["activation"] >= first["record"]["theta"])
    assert [m["name"] for m in doc["modules"] if m["winner"]] == ["turn_left"]
    assert doc["effects"] == first["effects"] and doc["effects"][0]["gate"] is True
    assert doc["bias"]["turn_left"] == 30.0
    assert doc["propositions"] == first["propositions"]
    assert doc["theta"] == 45.0


def test_text_output(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _explain(capsys, str(scenario_file), "--tick", "15")
    assert code == 0
    assert "turn_left *" in out  # the winner is starred
    assert "turn_left won: executable, activation" in out
    assert "left_turn" in out and "yes 0.700" in out  # the effect node's posterior
    assert "β per module:" in out and "true propositions: near_obstacle, shade_area" in out
    assert "tick 15" in out and "as asked" in out


def test_a_tick_with_nothing_selected(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _explain(capsys, str(scenario_file), "--tick", "5", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["tick"] == 5 and doc["selected"] is None
    assert doc["reason"].startswith("nothing selected") and "go_straight keeps running" in doc["reason"]


def test_baseline_has_no_effect_nodes(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _explain(capsys, str(scenario_file), "--arm", "baseline", "--tick", "15")
    assert code == 0 and "baseline arm, β ≡ 0" in out and "turn_right won" in out


def test_tick_beyond_the_end_exit_2(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    last = _fake_rows(scenario_file)[-1]["tick"]
    code, _, err = _explain(capsys, str(scenario_file), "--tick", str(last + 1))
    assert code == 2 and f"its last tick is {last}" in err and "Traceback" not in err
    code, out, _ = _explain(capsys, str(scenario_file), "--tick", str(last), "--json")
    assert code == 0 and json.loads(out)["tick"] == last


def test_negative_tick_exit_2(scenario_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _explain(capsys, str(scenario_file), "--tick", "-1")
    assert code == 2 and "--tick" in err


def test_no_avoidance_falls_back_to_the_last_tick(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    class Calm(FakeController):
        def run(self, seed: int, trace: bool = False, on_tick: Any = None) -> Any:
            def strip(row: dict[str, Any]) -> None:
                row["propositions"] = [p for p in row["propositions"] if p != "near_obstacle"]
                on_tick(row)
            return super().run(seed, trace, strip)

    monkeypatch.setattr(experiment, "_default_factory", lambda sc, arm: Calm(sc, arm))
    path = write_fake_scenario(tmp_path)
    code, out, _ = _explain(capsys, str(path), "--json")
    doc = json.loads(out)
    assert code == 0 and "last tick" in doc["chosen_by"]
    assert doc["tick"] == _fake_rows(path)[-1]["tick"]


def test_counterfactual_without_beta() -> None:
    # turn_left wins only thanks to β: before β ("decayed") turn_right was ahead
    comps = {"turn_left": {"decayed": 30.0, "bias": 30.0, "activation": 60.0},
             "turn_right": {"decayed": 50.0, "bias": 0.0, "activation": 50.0}}
    row = {"tick": 3, "time": 0.4, "record": {"activation": {"turn_left": 60.0, "turn_right": 50.0},
                                               "components": comps, "executable": {"turn_left": True, "turn_right": True},
                                               "theta": 45.0, "selected": "turn_left"},
           "bias": {"turn_left": 30.0, "turn_right": 0.0}, "effects": [], "propositions": ["near_obstacle"],
           "running": "turn_left"}
    doc = explain_row(row)
    assert "above the runner-up turn_right (50)" in doc["reason"]
    assert "without it turn_right would win" in doc["reason"]
    text = format_explanation({"scenario": "s", "seed": 1, "arm": "proposed", "chosen_by": "as asked", **doc})
    assert text.count("activation ") >= 1 and "turn_left *" in text
