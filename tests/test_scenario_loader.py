"""Scenario files: schema errors name file and key path; geometry is checked before a run;
the seeded layout is reproducible and free of overlaps."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given, strategies as st

from bayesarb.errors import ScenarioError
from bayesarb.scenario import load_scenario, sample_layout, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]


def base_doc(tmp_path: Path) -> dict:
    (tmp_path / "bn.yaml").write_text("modules: []\n")
    return {
        "name": "t",
        "arena": {"width": 1.0, "height": 1.0},
        "static_obstacles": {"count": 3, "radius": 0.03},
        "moving_obstacles": [{"motion": "wander", "count": 2, "speed": 0.05}],
        "goal": {"x": 0.9, "y": 0.9, "radius": 0.1},
        "robot": {"start": {"x": [0.1, 0.4], "y": [0.1, 0.4]}},
        "controller": {"behavior_network": "bn.yaml"},
    }


def write(tmp_path: Path, doc: dict) -> Path:
    p = tmp_path / "scenario.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_paths_resolve_relative_to_the_file(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, base_doc(tmp_path)))
    assert s.controller.behavior_network == (tmp_path / "bn.yaml").resolve()
    assert s.source == tmp_path / "scenario.yaml"


@pytest.mark.parametrize(
    "mutate, key, words",
    [
        (lambda d: d["moving_obstacles"][0].update(speed=-0.1), "moving_obstacles[0].speed", "greater than or equal"),
        (lambda d: d.pop("goal"), "goal", "required"),
        (lambda d: d["robot"].update(start={"x": 0.5, "y": 1.2}), "robot.start", "outside the arena"),
        (lambda d: d.update(static_obstacles={"positions": [[1.5, 0.5]]}), "static_obstacles.positions[0]", "outside"),
        (lambda d: d.update(static_obstacles={"positions": [[0.5, 0.5]]}) or d["robot"].update(start={"x": 0.51, "y": 0.5}),
         "robot.start", "inside static obstacle"),
        (lambda d: d["controller"].update(behavior_network="missing.yaml"), "controller.behavior_network", "not found"),
        (lambda d: d.update(colour="red"), "colour", "unknown key"),
        (lambda d: d.update(time_limit="long"), "time_limit", "number"),
        (lambda d: d.update(static_obstacles={"count": 150, "radius": 0.05}), "static_obstacles.count", "do not fit"),
        (lambda d: d["robot"].update(start={"x": [0.6, 0.2], "y": [0.1, 0.2]}), "robot.start", "above upper bound"),
        (lambda d: d["goal"].update(x=3), "goal", "outside the arena"),
    ],
)
def test_bad_scenarios_name_file_and_key_path(tmp_path: Path, mutate, key: str, words: str) -> None:
    doc = base_doc(tmp_path)
    mutate(doc)
    path = write(tmp_path, doc)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert str(path) in msg
    assert key in msg, msg
    assert words in msg, msg
    assert info.value.exit_code == 2


def test_not_a_mapping(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text("- just\n- a list\n")
    with pytest.raises(ScenarioError, match="must be a mapping"):
        load_scenario(p)


def test_layout_is_seeded_and_same_for_every_call(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, base_doc(tmp_path)))
    assert sample_layout(s, 5) == sample_layout(s, 5)
    assert sample_layout(s, 5) != sample_layout(s, 6)


@given(seed=st.integers(0, 2**32 - 1))
def test_layout_has_no_overlaps_and_stays_inside(seed: int) -> None:
    s = load_scenario(ROOT / "scenarios" / "paper.yaml")
    lay = sample_layout(s, seed)
    discs = [(c.x, c.y, c.radius) for c in lay.cylinders]
    discs.append((lay.robot[0], lay.robot[1], s.robot.diameter / 2))
    discs += [(m.x, m.y, m.diameter / 2) for m in lay.moving]
    for i, (x, y, r) in enumerate(discs):
        assert r <= x <= 1 - r and r <= y <= 1 - r
        for a, b, c in discs[:i]:
            assert math.hypot(x - a, y - b) >= r + c
    lo, hi = s.robot.start.x
    assert lo <= lay.robot[0] <= hi
    assert len(lay.moving) == 2 and len(lay.cylinders) == 4


@given(seed=st.integers(0, 2**32 - 1))
def test_a_random_robot_start_keeps_clear_of_a_moving_obstacle_with_a_fixed_start(seed: int) -> None:
    """The robot is drawn from a region that holds a fixed moving-obstacle start: every
    seed's robot starts at least both radii plus the placement gap (0.05 m) from it, and
    so do the random cylinders."""
    doc = {"name": "t", "arena": {"width": 1.0, "height": 1.0}, "static_obstacles": {"count": 3, "radius": 0.03},
           "moving_obstacles": [{"name": "a", "motion": "straight", "speed": 0.05,
                                 "start": {"x": 0.3, "y": 0.3, "heading": 0.0}}],
           "goal": {"x": 0.9, "y": 0.9, "radius": 0.1},
           "robot": {"start": {"x": [0.2, 0.5], "y": [0.2, 0.5]}},
           "controller": {"behavior_network": "bayesarb:paper_bn"}}
    s = scenario_from_dict(doc)
    lay = sample_layout(s, seed)
    (m,) = lay.moving
    assert (m.x, m.y) == (0.3, 0.3)
    assert math.hypot(lay.robot[0] - 0.3, lay.robot[1] - 0.3) >= 0.035 + 0.035 + 0.05
    for c in lay.cylinders:
        assert math.hypot(c.x - 0.3, c.y - 0.3) >= c.radius + 0.035


def test_overrides_replace_only_what_is_given(tmp_path: Path) -> None:
    s = scenario_from_dict(base_doc(tmp_path), file=tmp_path / "x.yaml")
    t = s.with_overrides(world="pybullet", **{"controller.engine": "pomegranate"})
    assert (t.world, t.controller.engine) == ("pybullet", "pomegranate")
    assert t.controller.behavior_network == s.controller.behavior_network
    assert s.with_overrides(world=None) is s


def _validate_with(tmp_path: Path, doc: dict, text: str, capsys: pytest.CaptureFixture[str]) -> tuple[Path, str]:
    """``doc`` written as a scenario with ``text`` appended; ``validate`` must fail with
    exit code 2: the file and what it printed."""
    from bayesarb.cli import main

    path = write(tmp_path, doc)
    path.write_text(path.read_text() + text)
    assert main(["validate", str(path)]) == 2
    return path, capsys.readouterr().out


@pytest.mark.parametrize("text, key", [
    ("sensors:\n  5: {noise: 0.1}\n", "sensors.5"),
    ("moving_obstacles:\n  - {motion: wander, params: {7: 1}}\n", "moving_obstacles[0].params.7"),
    ("arms:\n  3: {bias: true}\n", "arms.3"),
    ("expect: {5: 1}\n", "expect.5"),
])
def test_an_integer_key_reads_as_a_key_not_a_list_index(tmp_path: Path, text: str, key: str,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    # an integer mapping key was written like a list index (sensors[5]: Input should be a
    # valid string), beside moving_obstacles[0], which is one
    doc = base_doc(tmp_path)
    doc.pop("moving_obstacles")
    path, out = _validate_with(tmp_path, doc, text, capsys)
    number = key.rsplit(".", 1)[1]
    assert f"{path}: {key}: a key must be a string, got {number}; a number is not a name: quote it" in out, out


@pytest.mark.parametrize("text, where, key", [
    ("true: 3\n", "true: ", "True"),                 # a top-level key YAML reads as a boolean
    ("sensors:\n  on: {noise: 0.1}\n", "", None),    # 'on' is a string in YAML 1.2: an unknown sensor, no key error
    ("arms:\n  false: {bias: true}\n", "arms.false: ", "False"),
])
def test_a_boolean_key_is_named_as_the_file_has_it(tmp_path: Path, text: str, where: str, key: str | None,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    # pydantic holds a key true as 1 in its error's location: the message said
    # "1: a key must be a string, got 1"; the key path and the key are now as the file has them
    path, out = _validate_with(tmp_path, base_doc(tmp_path), text, capsys)
    if key is None:
        assert "a key must be a string" not in out, out
    else:
        assert f"{path}: {where}a key must be a string, got {key}; unquoted {key.lower()} is a boolean" in out, out
        assert "got 1" not in out and "got 0" not in out, out


@pytest.mark.parametrize("text, expected", [
    # a misspelt key leaves a required one missing: the misspelling is the problem to report
    ("gaol: {x: 0.9, y: 0.9}\n", "gaol: unknown key (did you mean 'goal'?)"),
    # scenarios have no extends: (network files do): it is named, not the keys the base would give
    ("extends: paper.yaml\n", "extends: unknown key: a scenario has no extends: (network files do)"),
])
def test_an_unknown_key_is_reported_before_the_missing_keys_it_explains(
        tmp_path: Path, text: str, expected: str, capsys: pytest.CaptureFixture[str]) -> None:
    doc = base_doc(tmp_path)
    doc.pop("goal")
    path, out = _validate_with(tmp_path, doc, text, capsys)
    assert f"{path}: {expected}" in out, out
    assert "(and 1 more problem(s))" in out, out  # goal is still missing, and counted
