"""The controller's results on a frozen copy of the paper scenario match a golden file,
and the loop's Python-float fast paths give the floats of the numpy code they stand in for.

``tests/data/golden_paper.json`` was generated (``tests/data/golden/make_golden.py``) from
the implementation before its performance work; every later optimisation of the world,
the robot kit, the behavior network or the control loop must leave the results alone.
Summaries (outcome, ticks, path length, clearance, behaviors) must be identical; one
short episode's trace is compared value by value, floats within 1e-9 (room for a
reordered float sum, nothing more).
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
    for g, w in zip(got, GOLDEN["summaries"][arm]):
        assert g == w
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


# -- the fast paths against the code they replace --------------------------------------
# The loop's Python-float paths must give the very floats of the numpy paths they stand
# in for (which stay in the code for large inputs); these tests compare them directly.


@pytest.fixture(scope="module")
def world(scenario):
    from bayesarb_kinematic.world import KinematicWorld

    return KinematicWorld(scenario)


def test_python_ray_casts_equal_the_numpy_narrow_phase(world, monkeypatch) -> None:
    import bayesarb_kinematic.world as kw

    rng = np.random.default_rng(11)
    for seed in range(40):
        world.reset(seed)
        for _ in range(15):
            k = int(rng.integers(1, 17))
            o = rng.uniform(-0.05, 1.05, (k, 2))
            a = rng.uniform(-4.0, 4.0, k)
            if rng.random() < 0.3:  # rays along the walls' directions: the parallel case
                a[:] = rng.choice([0.0, np.pi / 2, np.pi, -np.pi / 2])
            max_range = float(rng.choice([0.05, 0.1, 0.5, 2.0]))
            robots = bool(rng.integers(0, 2))
            monkeypatch.setattr(kw, "_SCALAR_RAYS", 0)
            want = world.ray_distances(o, a, max_range, include_robots=robots)
            monkeypatch.setattr(kw, "_SCALAR_RAYS", 10**9)
            got = world.ray_distances(o, a, max_range, include_robots=robots)
            got_list = world.ray_distances_list(o[:, 0].tolist(), o[:, 1].tolist(), a.tolist(), max_range,
                                                include_robots=robots)
            assert np.array_equal(got, want) and got_list == want.tolist()


def test_python_light_equals_numpy(world) -> None:
    rng = np.random.default_rng(12)
    for _ in range(200):
        p = rng.uniform(0.0, 1.0, (20, 2)) if rng.random() < 0.5 else rng.uniform(0.7, 1.0, (20, 2))
        a = rng.uniform(-4.0, 4.0, 20)
        want = world.light_intensity(p, a)  # 20 points: the numpy code
        assert world.light_intensity_list(p[:, 0].tolist(), p[:, 1].tolist(), a.tolist()) == want.tolist()
        assert np.array_equal(world.light_intensity(p[:8], a[:8]), want[:8])


def test_python_broad_phase_and_free_drive_equal_numpy(world) -> None:
    rng = np.random.default_rng(13)
    decided = set()
    for seed in range(300):
        world.reset(seed)
        wheels = rng.uniform(-1.0, 1.0, (len(world.body_names), 2)) * float(rng.choice([0.1, 1.0, 3.0]))
        xy, hd = world._pos.tolist(), world._heading.tolist()
        want = world._may_touch(wheels)
        assert world._may_touch_py([tuple(w) for w in wheels.tolist()], xy) == want
        decided.add(want is None)
        if want is None:
            world._drive_free(wheels)
            pos, head = world._pos.copy(), world._heading.copy()
            world._pos, world._heading = np.array(xy), np.array(hd)
            world._drive_free_py([tuple(w) for w in wheels.tolist()], xy, hd)
            assert np.array_equal(world._pos, pos) and np.array_equal(world._heading, head)
    assert decided == {True, False}  # both branches were exercised


def test_small_maes_path_equals_the_sparse_code(scenario) -> None:
    controller = Controller(scenario, "proposed")
    small = controller.network
    sparse = type(small)(controller.spec)
    sparse._small = False
    assert small._small
    props = sorted(controller.spec.propositions)
    rng = np.random.default_rng(14)
    for _ in range(300):
        state = {p for p in props if rng.random() < 0.4}
        bias = {m: float(controller.xi) for m in controller.module_names if rng.random() < 0.3}
        a, b = small.step(state, bias), sparse.step(state, bias)
        assert a.to_json() == b.to_json()
        assert np.array_equal(small.activation, sparse.activation) and small.theta == sparse.theta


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
