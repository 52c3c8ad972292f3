"""``bayesarb spread`` (DESIGN §8)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from bayesarb.cli import main
from bayesarb.plugins import PluginHost, reset_host
from bayesarb.testing.behaviornet import three_module_document

EXAMPLE = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "khepera_bn.yaml"
# the three-module network whose activations tests/test_maes_hand.py works out by hand
THREE = three_module_document()


@pytest.fixture(autouse=True)
def only_maes_plugin():
    """Only the dynamics plugin: no behaviors are registered, so any behavior name loads."""
    reset_host(PluginHost(allow=["maes"]))
    yield
    reset_host(None)


@pytest.fixture
def three(tmp_path):
    path = tmp_path / "three.yaml"
    path.write_text(yaml.safe_dump(THREE))
    return str(path)


def test_json_matches_the_contract_and_hand_numbers(three, capsys):
    assert main(["spread", three, "--state", "p", "--ticks", "3", "--bias", "a=10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["ticks"] and len(out["ticks"]) == 3
    assert all(set(t) == {"activation", "selected", "theta"} for t in out["ticks"])
    t1 = out["ticks"][0]
    # tick 1 (see test_maes_hand.py): 7.5, 15, 7.5 plus β_a = 10 → a = 17.5 < θ = 25
    assert t1["activation"] == pytest.approx({"a": 17.5, "b": 15.0, "c": 7.5})
    assert t1["selected"] is None and t1["theta"] == 25.0
    assert out["ticks"][1]["theta"] == pytest.approx(22.5)


def test_min_cho_and_plain_table(three, capsys):
    assert main(["spread", three, "--state", "p", "--ticks", "2", "--dynamics", "min-cho"]) == 0
    text = capsys.readouterr().out
    assert "tick 1" in text and "tick 2" in text and "selected: a" in text
    assert "a*" in text  # the winner is marked
    assert "backward" in text and "conflictor" in text


def test_the_shipped_example_runs(capsys):
    assert main(["spread", str(EXAMPLE), "--state", "near_obstacle,shade_area", "--ticks", "4",
                 "--bias", "turn_right=30", "--json"]) == 0
    ticks = json.loads(capsys.readouterr().out)["ticks"]
    assert ticks[0]["selected"] == "turn_right"


@pytest.mark.parametrize("argv,message", [
    (["--bias", "aa=1"], "unknown module 'aa' (did you mean 'a'?)"),
    (["--bias", "a"], "expected MODULE=x"),
    (["--bias", "a=lots"], "must be a number"),
    (["--bias", "a=-1"], "must be finite and >= 0"),
    (["--bias", "a=1_0"], "bias of 'a' must be a number, got '1_0'"),
    (["--bias", "a=inf"], "bias of 'a' must be a number, got 'inf'"),
    (["--bias", "a=1", "--bias", "a=2"], "given twice"),
    (["--ticks", "0"], "--ticks: must be at least 1"),
    (["--dynamics", "mae"], "unknown dynamics 'mae' (did you mean 'maes'?)"),
])
def test_bad_input_exits_2_with_a_message(three, capsys, argv, message):
    assert main(["spread", three, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_a_typo_in_the_state_is_an_error_an_unused_proposition_a_warning(capsys):
    assert main(["spread", str(EXAMPLE), "--state", "near_obstacle,shade_ara"]) == 2
    assert "unknown proposition 'shade_ara' (did you mean 'shade_area'?)" in capsys.readouterr().err
    # a real perception proposition the network does not use is not a typo of near_obstacle
    assert main(["spread", str(EXAMPLE), "--state", "near_obstacle,obstacle_left", "--ticks", "1"]) == 0
    assert "proposition 'obstacle_left' is not used" in capsys.readouterr().err


def test_unused_proposition_is_a_warning(three, capsys):
    assert main(["spread", three, "--state", "p,elephant", "--ticks", "1", "--json"]) == 0
    captured = capsys.readouterr()
    assert "warning: proposition 'elephant' is not used" in captured.err
    assert json.loads(captured.out)["ticks"][0]["activation"]["a"] == pytest.approx(7.5)


def test_bad_network_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("modules: []\n")
    assert main(["spread", str(bad), "--state", "p"]) == 2
    assert f"{bad}: modules: must be a non-empty list" in capsys.readouterr().err
