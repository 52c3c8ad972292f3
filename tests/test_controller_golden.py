"""The controller's results on a frozen copy of the paper scenario match a golden file.

``tests/data/golden_paper.json`` was generated (``tests/data/golden/make_golden.py``) from
the implementation before its performance work; every later change to the world, the
robot kit, the behavior network or the control loop that is not meant to change the
science must leave the results alone. Outcomes, tick counts and behavior counts must be
identical; floats (path length, clearance, one short episode's trace value by value)
agree within 1e-9: room for a reordered float sum or another way of writing the same
formula, nothing more. Everything is read through the public API.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bayesarb.control import Controller
from bayesarb.experiment import trial_seeds
from bayesarb.scenario import load_scenario

DATA = Path(__file__).resolve().parent / "data"
GOLDEN = json.loads((DATA / "golden_paper.json").read_text())
TOL = 1e-9


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(DATA / "golden" / "paper.yaml")


def _assert_close(got: Any, want: Any, path: str = "") -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) == set(want), f"{path}: keys {sorted(got)} != {sorted(want)}"
        for k in want:
            _assert_close(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{path}: length {len(got)} != {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            _assert_close(g, w, f"{path}[{i}]")
    elif isinstance(want, float) and not isinstance(got, bool) and isinstance(got, (int, float)):
        assert math.isclose(got, want, rel_tol=0.0, abs_tol=TOL), f"{path}: {got!r} != {want!r}"
    else:
        assert got == want, f"{path}: {got!r} != {want!r}"


def test_golden_seeds_are_the_experiment_seeds() -> None:
    # the golden seeds are trials of `bayesarb compare` on the paper scenario
    seeds = trial_seeds(2005, 20)
    assert all(s in seeds for s in GOLDEN["seeds"]) and GOLDEN["trace_seed"] in seeds


@pytest.mark.parametrize("arm", ["baseline", "proposed"])
def test_summaries_match_golden(scenario, arm: str) -> None:
    controller = Controller(scenario, arm)
    try:
        got = [json.loads(json.dumps(controller.run(s).summary)) for s in GOLDEN["seeds"]]
    finally:
        controller.close()
    for k, (g, w) in enumerate(zip(got, GOLDEN["summaries"][arm])):
        _assert_close(g, w, f"{arm}[{k}]")
    # the golden set covers every outcome, so a change in any branch shows
    outcomes = {w["outcome"] for a in GOLDEN["summaries"].values() for w in a}
    assert outcomes == {"success", "timeout", "collision"}


@pytest.mark.parametrize("arm", ["baseline", "proposed"])
def test_trace_matches_golden(scenario, arm: str) -> None:
    controller = Controller(scenario, arm)
    try:
        rows = controller.run(GOLDEN["trace_seed"], trace=True).trace
    finally:
        controller.close()
    want = GOLDEN["traces"][arm]
    got = json.loads(json.dumps([{k: row[k] for k in want[0]} for row in rows]))
    _assert_close(got, want, "trace")


def test_compute_bias_by_hand() -> None:
    from bayesarb.bayesnet import bayesnet_from_dict, compute_bias

    model = bayesnet_from_dict({
        "name": "t",
        "nodes": [
            {"name": "g", "states": ["approach", "go_away"], "cpt": [0.5, 0.5]},
            {"name": "e", "states": ["left", "right", "none"], "parents": ["g"],
             "cpt": [[0.2, 0.3, 0.5], [0.3, 0.3, 0.4]]},
        ],
        "effects": [{"node": "e", "gate": {"g": "approach"},
                     "behaviors": {"left": "turn_left", "right": "turn_right", "none": None}}],
    })
    mods = ["turn_left", "turn_right"]
    # gate holds, "right" most probable -> turn_right gets xi
    bias, rep = compute_bias(model, {"g": np.array([0.6, 0.4]), "e": np.array([0.2, 0.5, 0.3])}, 2.0, mods)
    assert bias == {"turn_left": 0.0, "turn_right": 2.0} and rep[0]["most_probable"] == "right"
    # a tie between states goes to the first one
    bias, rep = compute_bias(model, {"g": np.array([0.6, 0.4]), "e": np.array([0.4, 0.4, 0.2])}, 2.0, mods)
    assert bias == {"turn_left": 2.0, "turn_right": 0.0}
    # the gate state must be strictly the most probable: a tie, or NaN, closes it
    for g in ([0.5, 0.5], [0.6, float("nan")]):
        bias, rep = compute_bias(model, {"g": np.array(g), "e": np.array([0.2, 0.5, 0.3])}, 2.0, mods)
        assert bias == {"turn_left": 0.0, "turn_right": 0.0} and rep[0]["gate"] is False


def test_an_episode_without_detail_decides_the_same(scenario) -> None:
    """Untraced, the controller asks the engine for β's nodes only and skips β's report:
    every tick's β, selection and command are those of the detailed episode, and the
    posteriors it holds are the detailed ones' of those nodes, bit for bit."""
    from bayesarb.bias import bias_nodes

    controller = Controller(scenario, "proposed")
    try:
        reads = bias_nodes(controller.model)
        assert controller.bias_reads == reads and 0 < len(reads) < len(controller.model)
        # one episode after the other (they share the controller's networks)
        rows = []
        episode = controller.start(GOLDEN["trace_seed"])
        while True:
            r = episode.step()
            rows.append((r.bias, r.selected, r.command, {k: r.posteriors[k].copy() for k in reads}, len(r.effects)))
            if r.outcome is not None:
                break
        episode = controller.start(GOLDEN["trace_seed"], detail=False)
        ticks = 0
        for bias, selected, command, post, n_effects in rows:
            r = episode.step()
            assert (r.bias, r.selected, r.command) == (bias, selected, command)
            assert list(r.posteriors) == list(reads) and r.effects == [] and n_effects == len(controller.model.effects)
            for k in reads:
                assert np.array_equal(r.posteriors[k], post[k]), k
            ticks += 1
        assert r.outcome is not None and ticks == len(rows)
    finally:
        controller.close()
