"""The Khepera kit's ground truth (``bayesarb_khepera.truth``): hand-worked geometry,
finite differences of the true poses as the independent check of the rates, the
sector boundaries the paper model's nodes use, and ``--truth`` traces end to end."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from bayesarb.bayesnet import load_bayesnet
from bayesarb.cli import main
from bayesarb.interfaces import Observation, Pose
from bayesarb.scenario import Cylinder, Layout, MovingObstacleStart, scenario_from_dict
from bayesarb_khepera.perception import EVIDENCE_NODES
from bayesarb_khepera.truth import (
    POSITION_OF_SENSOR,
    BodyTruth,
    Situation,
    TruthTracker,
    position_sector,
    side_sector,
    situation,
    situation_states,
)

ROOT = Path(__file__).resolve().parents[1]
R = 0.035  # robot and obstacle radius (diameter 0.07, the scenario default)


def _scenario():
    return scenario_from_dict({
        "name": "truth", "arena": {"width": 1.0, "height": 1.0},
        "goal": {"x": 0.9, "y": 0.9},
        "robot": {"start": {"x": 0.5, "y": 0.5, "heading": 0.0}},
        "controller": {"behavior_network": str(ROOT / "scenarios/models/paper_bn.yaml")},
    })


def _layout(cylinders=(), moving=("ob",)) -> Layout:
    return Layout(0, tuple(Cylinder(f"cylinder{i}", x, y, r) for i, (x, y, r) in enumerate(cylinders)),
                  (0.5, 0.5, 0.0),
                  tuple(MovingObstacleStart(n, "still", 0.0, 0.0, 0.0, 0.0, 2 * R, {}) for n in moving))


def _obs(t, robot, **obstacles) -> Observation:
    return Observation(t, Pose(*robot), {k: Pose(*v) for k, v in obstacles.items()})


def test_a_disc_coming_head_on_hand_worked() -> None:
    s = _scenario()
    before = _obs(0.0, (0.5, 0.5, 0.0), ob=(0.705, 0.5, math.pi))
    now = _obs(0.1, (0.5, 0.5, 0.0), ob=(0.7, 0.5, math.pi))  # it moved 5 mm toward the robot in 0.1 s
    m = situation(s, _layout(), now, before).moving
    assert m.name == "ob" and m.kind == "moving"
    assert m.distance == pytest.approx(0.2 - 2 * R)
    assert m.bearing_deg == pytest.approx(0.0) and m.sector == "front" and m.side == "front"
    assert m.range_rate == pytest.approx(-0.05) and m.approaching
    assert m.motion_deg == pytest.approx(180.0)  # toward the robot, in its frame
    assert m.bearing_rate_deg == pytest.approx(0.0)


def test_robot_driving_at_the_west_wall_hand_worked() -> None:
    s = _scenario()
    before = _obs(0.0, (0.21, 0.5, math.pi), ob=(0.9, 0.1, 0.0))
    now = _obs(0.1, (0.2, 0.5, math.pi), ob=(0.9, 0.1, 0.0))
    st_ = situation(s, _layout(), now, before).static
    assert st_.name == "wall:west" and st_.kind == "static"
    assert st_.distance == pytest.approx(0.2 - R)
    assert st_.bearing_deg == pytest.approx(0.0, abs=1e-9) and st_.sector == "front"
    assert st_.range_rate == pytest.approx(-0.1)  # the robot's own 0.1 m/s toward it
    assert st_.motion_deg == pytest.approx(180.0)  # a still wall moves backwards relative to the robot


def test_nearest_static_is_a_cylinder_on_the_right_and_rotation_sweeps_the_bearing() -> None:
    s = _scenario()
    lay = _layout(cylinders=[(0.5, 0.4, 0.03)])
    before = _obs(0.0, (0.5, 0.5, -0.1), ob=(0.9, 0.9, 0.0))
    now = _obs(0.1, (0.5, 0.5, 0.0), ob=(0.9, 0.9, 0.0))  # turning left on the spot at 1 rad/s
    st_ = situation(s, lay, now, before).static
    assert st_.name == "cylinder0"
    assert st_.distance == pytest.approx(0.1 - R - 0.03)
    assert st_.bearing_deg == pytest.approx(-90.0) and st_.sector == "right" and st_.side == "right"
    assert st_.range_rate == pytest.approx(0.0, abs=1e-12)
    assert st_.bearing_rate_deg == pytest.approx(-math.degrees(1.0))  # the robot turns, the world turns back
    assert st_.motion_deg is None  # pure rotation: the robot's centre does not move


@pytest.mark.parametrize("bearing, position, side", [
    (0.0, "front", "front"), (27.0, "front", "front"), (28.0, "front_left", "left"),
    (67.0, "front_left", "left"), (68.0, "left", "left"), (124.0, "left", "left"),
    (126.0, "rear", "rear"), (180.0, "rear", "rear"), (-126.0, "rear", "rear"),
    (-124.0, "right", "right"), (-68.0, "right", "right"), (-67.0, "front_right", "right"),
    (-28.0, "front_right", "right"), (-27.0, "front", "front"), (360.0 + 90.0, "left", "left"),
])
def test_sector_boundaries_are_halfway_between_sensor_directions(bearing, position, side) -> None:
    # sensors at 90, 45, 10, -10, -45, -90, 160, -160 degrees: the boundaries are the midpoints
    # 27.5, 67.5, 125 (and their mirror images)
    assert position_sector(bearing) == position and side_sector(bearing) == side


def test_sector_names_are_the_paper_model_states() -> None:
    model = load_bayesnet(ROOT / "scenarios/models/paper_bayes.yaml")
    positions = model.node("position_of_obstacles").states
    assert set(POSITION_OF_SENSOR) | {"none"} == set(positions)
    # the same grouping of sensors as the script that wrote the model's CPT
    spec = importlib.util.spec_from_file_location("build_paper_bayes", ROOT / "scenarios/models/build_paper_bayes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    for state, sensors in mod.POSITION_SENSORS.items():
        assert all(POSITION_OF_SENSOR[i] == state for i in sensors)


@given(x=st.floats(0.15, 0.85), y=st.floats(0.15, 0.85), h=st.floats(-3.1, 3.1),
       ox=st.floats(0.1, 0.9), oy=st.floats(0.1, 0.9),
       v=st.floats(-0.1, 0.1), w=st.floats(-2.0, 2.0), ov=st.floats(-0.1, 0.1), oh=st.floats(-3.1, 3.1))
def test_rates_agree_with_finite_differences_of_the_true_distance_and_bearing(x, y, h, ox, oy, v, w, ov, oh) -> None:
    if math.hypot(x - ox, y - oy) < 0.12:
        return  # keep the bodies apart: the rates are smooth there
    s = _scenario()
    dt = 1e-5  # small enough that constant velocities make the rates the derivatives

    def pose(t):
        return _obs(t, (x + v * t * math.cos(h), y + v * t * math.sin(h), h + w * t),
                    ob=(ox + ov * t * math.cos(oh), oy + ov * t * math.sin(oh), oh))

    a = situation(s, _layout(), pose(0.0), pose(-dt), dt).moving
    b = situation(s, _layout(), pose(dt), pose(0.0), dt).moving
    assert a.range_rate == pytest.approx((b.distance - a.distance) / dt, abs=1e-3)
    db = (b.bearing_deg - a.bearing_deg + 180.0) % 360.0 - 180.0
    assert a.bearing_rate_deg == pytest.approx(db / dt, abs=0.5)


def _body(bearing, rate, distance=0.02, range_rate=-0.05, sector=None):
    return BodyTruth("ob", "moving", distance, bearing, sector or position_sector(bearing), side_sector(bearing),
                     range_rate, rate, None)


def test_situation_states_hand_worked() -> None:
    # on the left (80°), 0.3 s ago at 80 - 200 * 0.3 = 20° (front): it came from the front
    st_ = situation_states(Situation(1.0, _body(80.0, 200.0), None))
    assert st_ == {"position_of_obstacles": "left", "distance_of_obstacles": "approach",
                   "left_object": "front2left", "right_object": "none", "front_object": "none",
                   "rear_object": "none"}
    # ahead (0°), 0.3 s ago at 0 - (-100) * 0.3 = 30° (left): it came from the left, moving away
    st_ = situation_states(Situation(1.0, _body(0.0, -100.0, range_rate=0.02), None))
    assert st_["front_object"] == "left2front" and st_["distance_of_obstacles"] == "go_away"
    assert st_["position_of_obstacles"] == "front"
    # the static body is nearer: it decides
    st_ = situation_states(Situation(1.0, _body(0.0, 0.0, distance=0.04),
                                     BodyTruth("wall:north", "static", 0.01, -90.0, "right", "right", 0.0, 0.0, None)))
    assert st_["position_of_obstacles"] == "right" and st_["right_object"] == "right"
    # nothing within the IR range: none everywhere, no trend
    st_ = situation_states(Situation(1.0, _body(0.0, 0.0, distance=0.06), None))
    assert "distance_of_obstacles" not in st_ and set(st_.values()) == {"none"}
    for node, state in situation_states(Situation(1.0, _body(150.0, 50.0), None)).items():
        states = EVIDENCE_NODES.get(node) or load_bayesnet(ROOT / "scenarios/models/paper_bayes.yaml").node(node).states
        assert state in states


def test_tracker_needs_reset_and_measures_the_last_step() -> None:
    s = _scenario()
    tr = TruthTracker(s)
    with pytest.raises(RuntimeError):
        tr.update(_obs(0.0, (0.5, 0.5, 0.0), ob=(0.7, 0.5, 0.0)))
    first = tr.reset(_layout(), _obs(0.0, (0.5, 0.5, 0.0), ob=(0.7, 0.5, 0.0)))
    assert first.moving.range_rate == 0.0 and first.moving.motion_deg is None  # still at the start
    nxt = tr.update(_obs(0.1, (0.51, 0.5, 0.0), ob=(0.7, 0.5, 0.0)))
    assert nxt.moving.range_rate == pytest.approx(-0.1)
    assert tr.lookback_s == pytest.approx(0.3)


@pytest.fixture
def short_head_on(tmp_path: Path) -> Path:
    doc = yaml.safe_load((ROOT / "scenarios" / "head_on.yaml").read_text())
    doc["time_limit"] = 2
    for key in ("behavior_network", "bayesian_network"):
        doc["controller"][key] = str((ROOT / "scenarios" / doc["controller"][key]).resolve())
    doc.pop("expect", None)
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_run_truth_records_the_true_situation_and_changes_nothing_else(short_head_on: Path, tmp_path: Path,
                                                                       capsys) -> None:
    assert main(["run", str(short_head_on), "--out", str(tmp_path / "a"), "--truth"]) == 0
    assert main(["run", str(short_head_on), "--out", str(tmp_path / "b")]) == 0
    with_truth = [json.loads(line) for line in (tmp_path / "a" / "trace.jsonl").read_text().splitlines()]
    plain = [json.loads(line) for line in (tmp_path / "b" / "trace.jsonl").read_text().splitlines()]
    assert len(with_truth) == len(plain) and "truth" not in plain[0]
    assert [{k: v for k, v in r.items() if k != "truth"} for r in with_truth] == plain
    # the distance to the obstacle shrinks at the recorded range rate (head on, 0.15 m/s closing)
    d = [r["truth"]["moving"]["distance"] for r in with_truth]
    rate = with_truth[5]["truth"]["moving"]["range_rate"]
    assert (d[6] - d[5]) / 0.1 == pytest.approx(rate, abs=0.02)
    assert json.loads((tmp_path / "a" / "summary.json").read_text()) == json.loads(
        (tmp_path / "b" / "summary.json").read_text())


def test_truth_without_out_is_bad_input(short_head_on: Path, capsys) -> None:
    assert main(["run", str(short_head_on), "--truth"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["compare", str(short_head_on), "--trials", "1", "--truth"]) == 2
