"""The Khepera kit's motion additions: the odometry sensor, the khepera-motion perception
(synthetic sightings with known geometry, and its accuracy against the world's ground
truth), the back_away and wait behaviors, and the motion arm end to end."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bayesarb.bayesnet import load_bayesnet
from bayesarb.errors import InputError
from bayesarb_khepera import make_motion_perception
from bayesarb_khepera.motion_perception import MOTION_STATES, ir_distance
from bayesarb_khepera.odometry import OdometrySensor
from bayesarb_khepera.sensors import KHEPERA_RADIUS, SENSOR_ANGLES_DEG, ir_response
from bayesarb_khepera.yielding import BackAway, Wait

RHO = 0.035  # the obstacle radius the perception assumes


def _reading(bearing: float, surface: float, cone_deg: float = 20.0) -> np.ndarray:
    """IR readings of an obstacle at ``bearing`` (robot frame, radians), ``surface``
    metres from the rim: every sensor within ``cone_deg`` of it reads it."""
    ir = np.zeros(8)
    for i, a in enumerate(SENSOR_ANGLES_DEG):
        off = abs(math.degrees(math.remainder(bearing - math.radians(a), 2 * math.pi)))
        if off <= cone_deg:
            ir[i] = float(ir_response(surface))
    return ir


def _state(lik) -> str:
    return MOTION_STATES[int(np.argmax(lik))]


def test_ir_distance_inverts_the_response():
    for d in (0.004, 0.012, 0.02, 0.03, 0.04):
        assert ir_distance(ir_response(d)) == pytest.approx(d, abs=1e-9)


def test_static_obstacle_while_driving_straight_at_it_is_static():
    p = make_motion_perception(floor=0.05)
    target = 0.2  # obstacle centre at x = 0.2 on the robot's line
    states = []
    for k in range(8):
        x = 0.1 + 0.005 * k
        surface = target - x - KHEPERA_RADIUS - RHO
        lik = p.motion_likelihood(_reading(0.0, surface), np.array([x, 0.5, 0.0]))
        states.append(_state(lik))
    assert states[3:] == ["static"] * 5


def test_obstacle_keeping_its_distance_ahead_while_the_robot_drives_moves_the_same_way():
    p = make_motion_perception()
    states = [_state(p.motion_likelihood(_reading(0.0, 0.02), np.array([0.1 + 0.01 * k, 0.5, 0.0])))
              for k in range(8)]
    assert states[3:] == ["same_way"] * 5


def test_obstacle_closing_on_a_standing_robot_is_oncoming():
    p = make_motion_perception()
    states = [_state(p.motion_likelihood(_reading(0.0, 0.035 - 0.005 * k), np.array([0.3, 0.5, 0.0])))
              for k in range(6)]
    assert states[3:] == ["oncoming"] * 3


def test_static_obstacle_seen_while_turning_on_the_spot_is_not_read_as_moving():
    """The robot turns 0.1 rad per tick; a static obstacle sweeps across its sensors (the
    paper's perception sees it change sector every few ticks). Its range holds, and the
    turn widens the bearing's uncertainty, so at least two thirds of the informative ticks
    read it static (measured: 7 of 9), and never oncoming."""
    p = make_motion_perception()
    states = []
    for k in range(12):
        heading = 0.1 * k
        lik = p.motion_likelihood(_reading(-heading, 0.02), np.array([0.5, 0.5, heading % (2 * math.pi)]))
        if len(set(lik[1:])) > 1:  # informative: the track is long enough for a velocity
            states.append(_state(lik))
    assert len(states) >= 8
    assert states.count("static") >= 2 * len(states) / 3 and "oncoming" not in states, states


def test_nothing_seen_is_none_and_parameters_are_checked():
    p = make_motion_perception()
    assert _state(p.motion_likelihood(np.zeros(8), np.array([0.5, 0.5, 0.0]))) == "none"
    with pytest.raises(InputError, match="did you mean 'motion_window'"):
        make_motion_perception(motion_windw=3)
    with pytest.raises(InputError, match="moving_step"):
        make_motion_perception(moving_step=0)
    # the paper's parameters pass through with their meaning
    assert make_motion_perception(near_threshold=120).near_threshold == 120.0


def test_the_paper_perception_is_unchanged_by_the_motion_one():
    from bayesarb.bayesnet import Evidence  # noqa: F401
    from bayesarb_khepera.perception import KheperaPerception

    base, motion = KheperaPerception(), make_motion_perception()
    rng = np.random.default_rng(0)
    for k in range(10):
        ir = rng.uniform(0, 400, 8)
        light = rng.uniform(0, 1023, 8)
        a = base.perceive({"ir": ir, "light": light}, "go_straight")
        b = motion.perceive({"ir": ir, "light": light, "odometry": np.array([0.5, 0.5, 0.1 * k])}, "go_straight")
        assert a.propositions == b.propositions
        for node, lik in a.evidence.soft.items():
            assert np.allclose(lik, b.evidence.soft[node])
        assert "motion_seen" in b.evidence.soft and "motion_seen" not in a.evidence.soft


class _World:
    def __init__(self, x, y, h):
        from bayesarb.interfaces import Pose
        self.robot_pose = Pose(x, y, h)


def test_odometry_reads_the_pose_within_its_error_bound():
    sensor = OdometrySensor(noise=0.05)
    rng = np.random.default_rng(1)
    for _ in range(50):
        r = sensor.read(_World(0.3, 0.4, -0.5), rng)
        assert abs(r[0] - 0.3) <= 0.05 * 0.01 + 1e-12 and abs(r[1] - 0.4) <= 0.05 * 0.01 + 1e-12
        assert abs(math.remainder(r[2] - (-0.5), 2 * math.pi)) <= 0.05 * 0.02 + 1e-12
    exact = OdometrySensor(noise=0.0).read(_World(0.3, 0.4, -0.5), rng)
    assert exact.tolist() == pytest.approx([0.3, 0.4, 2 * math.pi - 0.5])


def test_back_away_and_wait_commands():
    assert (BackAway(speed=0.5).command({}, 0.1).left, BackAway(speed=0.5).command({}, 0.1).right) == (-0.05, -0.05)
    w = Wait().command({}, 0.1)
    assert (w.left, w.right) == (0.0, 0.0)


def _reverse_readings(own_steps: list[float], sensor: int = 1, d0: float = 0.012):
    """Readings of one tick per ``own_steps`` entry reversing at 5 mm per tick (heading 0)
    from an obstacle seen by ``sensor`` alone, whose range grows by the robot's travel
    times cos(bearing) plus that tick's entry (its own motion away): 0 is static."""
    bearing = math.radians(SENSOR_ANGLES_DEG[sensor])
    d, out = d0, []
    for tick, own in enumerate(own_steps):
        ir = np.zeros(8)
        ir[sensor] = float(ir_response(d))
        out.append({"ir": ir, "light": np.full(8, 300.0), "odometry": np.array([0.5 - 0.005 * tick, 0.5, 0.0])})
        d += 0.005 * math.cos(bearing) + own
    return out


FOLLOW = -0.005 * math.cos(math.radians(45.0))  # the range stays put: it follows the reverse


def test_back_away_swings_off_a_static_obstacle_only_once_its_range_says_static():
    """Hand-computed: an obstacle on sensor 1 (45° left) alone gives side = sin 45°; at
    swing 1 and max speed 0.1, s = 0.0707, the wheels (-0.05 + s, -0.05 - s) capped at
    0.1. Straight back until the track holds swing_ticks (3) sightings, and straight back
    from an obstacle that follows (its range does not grow with the travel)."""
    s = 0.1 * math.sin(math.radians(45.0))
    b = BackAway(swing=1.0)
    assert b.sensors == ("ir", "odometry")
    b.reset()
    b.on_selected()
    got = [(c.left, c.right) for c in (b.command(r, 0.1) for r in _reverse_readings([0.0] * 5))]
    assert got[:2] == [(-0.05, -0.05)] * 2
    assert got[2:] == [pytest.approx((-0.05 + s, -0.1))] * 3
    b.on_selected()  # a new reverse starts a new track
    assert [(c.left, c.right) for c in (b.command(r, 0.1) for r in _reverse_readings([FOLLOW] * 5))] == \
        [(-0.05, -0.05)] * 5
    right = BackAway(swing=0.5)  # on sensor 4 (45° right) the swing turns the other way
    right.on_selected()
    last = [right.command(r, 0.1) for r in _reverse_readings([0.0] * 3, sensor=4)][-1]
    half = 0.05 * math.sin(math.radians(45.0))
    assert (last.left, last.right) == pytest.approx((-0.05 - half, -0.05 + half))


@pytest.mark.parametrize("hold", [True, False])
def test_back_away_swing_hold_keeps_swinging_once_the_range_said_static(hold: bool):
    """Static for three ticks, then it follows: held, the swing goes on; not held, the
    reverse is straight again once the track's mean leaves swing_tol."""
    b = BackAway(swing=1.0, swing_hold=hold)
    b.on_selected()
    got = [b.command(r, 0.1) for r in _reverse_readings([0.0] * 3 + [FOLLOW] * 6)]
    assert got[2].left != got[2].right and (got[-1].left != got[-1].right) == hold


def test_back_away_without_swing_ignores_its_readings_and_needs_no_sensor():
    b = BackAway()
    assert b.sensors == () and (b.command({}, 0.1).left, b.command({}, 0.1).right) == (-0.05, -0.05)
    with pytest.raises(ValueError, match="swing_hold"):
        BackAway(swing=1.0, swing_hold=1)  # type: ignore[arg-type]


def test_a_behavior_reading_a_sensor_the_run_lacks_is_refused_naming_its_parameters(capsys):
    from bayesarb import cli

    paper = Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"
    argv = ["run", str(paper), "--arm", "baseline", "--set", "controller.behavior_network=bayesarb:motion_bn",
            "--set", "controller.bayesian_network=null", "--set", "controller.behavior_params={back_away: {swing: 0.5}}"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert f"{paper}: controller.behavior_params.back_away: behavior 'back_away'" in err
    assert "reads the sensor(s) odometry" in err and "its sensors: ir, light" in err
    assert cli.main([*argv, "--set", "sensors={odometry: {}}"]) == 0  # with the sensor it runs


def test_motion_model_is_temporal_and_keeps_the_paper_nodes():
    motion, paper = load_bayesnet("bayesarb:motion_bayes"), load_bayesnet("bayesarb:paper_bayes")
    assert motion.temporal is not None and motion.temporal.carried == ("obstacle", "encounter", "moving_away")
    prev = motion.node("previous_behavior").states
    assert prev[: len(paper.node("previous_behavior").states)] == paper.node("previous_behavior").states
    assert "back_away" in prev
    for node in paper.nodes:
        if node.name == "previous_behavior":
            continue
        got = motion.node(node.name).cpt
        if "previous_behavior" in node.parents:  # the paper's states of it: the paper's rows
            axis = node.parents.index("previous_behavior")
            got = np.take(got, range(node.cpt.shape[axis]), axis=axis)
        assert np.array_equal(got, node.cpt), node.name


@pytest.fixture(scope="module")
def ground_truth_scores():
    """benchmarks/motion_perception.py's scores on crossing and same_direction_left, 3
    episodes each (the module itself, for its summaries)."""
    import importlib
    import sys
    from collections import Counter

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        bench = importlib.import_module("motion_perception")
    finally:
        sys.path.pop(0)
    total: dict[str, Counter] = {}
    for name in ("crossing", "same_direction_left"):
        for k, c in bench.evaluate(name, 3, 0).items():
            total.setdefault(k, Counter()).update(c)
    return total, bench


def test_motion_perception_beats_the_paper_on_moving_obstacles_against_ground_truth(ground_truth_scores):
    """On ticks where a moving robot is near enough to be seen (crossing,
    same_direction_left; 3 episodes each), the filtered motion class must be right at
    least 15 points more often than the paper model's reading of its direction nodes
    (over every scenario, 10 episodes each: 39 % against 4 %,
    benchmarks/motion_perception.py)."""
    total, bench = ground_truth_scores
    s = bench.summarise(total)
    assert s["paper"]["moving_ticks"] > 50
    assert s["motion-filtered"]["moving_accuracy"] >= s["paper"]["moving_accuracy"] + 0.15, s


FAMILIES = sorted((Path(__file__).resolve().parents[1] / "scenarios" / "families").glob("*.yaml"))


@pytest.mark.parametrize("path", FAMILIES, ids=lambda p: p.stem)
def test_scenario_families_build_every_arm_and_draw_new_layouts(path):
    from bayesarb.arms import build_arm
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario, sample_layout

    scenario = load_scenario(path)
    host = get_host()
    for arm in ("baseline", "proposed", "motion"):
        build_arm(scenario, arm, host)
    a, b = sample_layout(scenario, 1), sample_layout(scenario, 2)
    assert a != b  # a family: each seed draws its own starts (and cylinders)


# -- the encounter timer: back away from what has just come into sight ahead -----------------

def _forward_encounter(model, ahead_rows, behind_rows, receding_rows):
    """The encounter and moving_away nodes' filtered marginals and P(yield_to =
    back_away), by plain HMM forward recursions on the model file's own CPTs
    (independent of the engine). The two carried chains share no parent, so given the
    evidence they stay independent, and yield_to (unobserved) joins them only as a
    child."""
    import yaml

    from bayesarb.resources import resolve_model_path

    raw = yaml.safe_load(Path(resolve_model_path("bayesarb:motion_bayes")).read_text())

    def transition(name):
        spec = next(n for n in raw["nodes"] if n["name"] == name)
        assert spec["parents"] == [f"{name}@prev"]
        return np.asarray(spec["cpt"], dtype=float)  # [prev, now]

    trans, away_trans = transition("encounter"), transition("moving_away")
    obs = model.node("ahead_seen").cpt            # [encounter, seen]
    behind_prior = model.node("behind_seen").cpt  # [seen]
    receding_cpt = model.node("receding").cpt     # [moving_away, receding]
    yield_cpt = model.node("yield_to").cpt        # [encounter, behind, receding, yield]
    belief = np.asarray(model.temporal.initial["encounter"], dtype=float)
    away = np.asarray(model.temporal.initial["moving_away"], dtype=float)
    out = []
    for ahead, behind, receding in zip(ahead_rows, behind_rows, receding_rows):
        belief = (belief @ trans) * (obs @ np.asarray(ahead))
        belief = belief / belief.sum()
        pb = behind_prior * np.asarray(behind)
        pb = pb / pb.sum()
        joint = (away @ away_trans)[:, None] * receding_cpt * np.asarray(receding)[None, :]  # [away, receding]
        joint = joint / joint.sum()
        away, pr = joint.sum(axis=1), joint.sum(axis=0)
        out.append((belief, away, float(np.einsum("e,b,r,ebr->", belief, pb, pr, yield_cpt[..., 1]))))
    return out


def test_encounter_filter_matches_a_hand_written_forward_recursion_and_backs_off_only_when_fresh():
    from bayesarb.bayesnet import Evidence
    from bayesarb_exact.engine import ExactEngine

    model = load_bayesnet("bayesarb:motion_bayes")
    engine = ExactEngine(model)
    engine.reset()
    no, yes, unknown = [0.99, 0.01], [0.01, 0.99], [1.0, 1.0]
    # clear road, then an obstacle comes into sight ahead, is lost, and is seen again;
    # then a long clear spell and an obstacle that stays in sight. What is in sight is
    # seen not to move away (the perception says so once it has tracked it), what is
    # not in sight says nothing about it
    ahead = [no] * 5 + [yes] * 3 + [no] * 3 + [yes] * 3 + [no] * 120 + [yes] * 40
    behind = [no] * len(ahead)
    receding = [[1.0, 0.05] if a is yes else unknown for a in ahead]
    expected = _forward_encounter(model, ahead, behind, receding)
    maps = []
    for a, b, r, (belief, away, p_back) in zip(ahead, behind, receding, expected):
        post = engine.posteriors(Evidence(soft={"ahead_seen": a, "behind_seen": b, "receding": r}))
        assert post["encounter"] == pytest.approx(belief, abs=1e-9)
        assert post["moving_away"] == pytest.approx(away, abs=1e-9)
        assert post["yield_to"][1] == pytest.approx(p_back, abs=1e-9)
        maps.append(model.node("yield_to").states[int(np.argmax(post["yield_to"]))])
    assert maps[:5] == ["no"] * 5                    # nothing ahead: no backing off
    assert maps[6:8] == ["back_away"] * 2            # the first sighting: back off
    assert maps[9] == "no"                           # lost from sight: no more
    assert maps[11:14] == ["no"] * 3                 # seen again while still known: the paper's turns
    assert maps[135] == "back_away"                  # forgotten: a new sighting is fresh again
    assert maps[-30:] == ["back_away"] * 30          # and backing off holds while it stays in sight
    # something moving away ahead is no reason to back off
    engine.reset()
    for a in [no] * 5 + [yes] * 2:
        post = engine.posteriors(Evidence(soft={"ahead_seen": a, "behind_seen": no, "receding": [0.05, 1.0]}))
    assert post["yield_to"][1] < 0.5


def test_encounter_never_backs_into_something_behind():
    from bayesarb.bayesnet import Evidence
    from bayesarb_exact.engine import ExactEngine

    model = load_bayesnet("bayesarb:motion_bayes")
    engine = ExactEngine(model)
    engine.reset()
    for a in ([0.99, 0.01],) * 5 + ([0.01, 0.99],) * 3:
        post = engine.posteriors(Evidence(soft={"ahead_seen": a, "behind_seen": [0.01, 0.99]}))
        assert post["yield_to"][1] < 0.5


def test_motion_perception_near_likelihoods_and_the_stall_check():
    p = make_motion_perception(near_threshold=120, softness=50, near_sensors=[1, 2, 3, 4], floor=0.05)
    ir = np.zeros(8)
    ir[2] = 200.0   # front sensor near
    ir[6] = 20.0    # rear sensor far
    odo = np.array([0.5, 0.5, 0.0])
    first = p.perceive({"ir": ir, "light": np.full(8, 300.0), "odometry": odo}, None).evidence.soft
    yes = 0.5 * (1 + math.tanh(0.5 * (200 - 120) / 25))
    no_rear = 0.5 * (1 + math.tanh(0.5 * (20 - 120) / 25))
    assert first["ahead_seen"] == pytest.approx([1 - yes, yes])
    assert first["behind_seen"] == pytest.approx([1 - no_rear, no_rear])
    # reversing and not moving: held from behind
    held = p.perceive({"ir": ir, "light": np.full(8, 300.0), "odometry": odo + [0.0002, 0, 0]}, "back_away")
    assert held.evidence.soft["behind_seen"] == pytest.approx([0.05, 1.0])
    # reversing and moving: the rear sensors decide
    moved = p.perceive({"ir": ir, "light": np.full(8, 300.0), "odometry": odo - [0.005, 0, 0]}, "back_away")
    assert moved.evidence.soft["behind_seen"] == pytest.approx([1 - no_rear, no_rear])


@pytest.mark.parametrize("own_step", [0.0, 0.003, -0.002])
def test_receding_is_the_range_change_net_of_the_robots_own_travel(own_step):
    """A front obstacle whose range changes by the robot's travel times cos(bearing) is
    not moving away; one whose range grows by ``own_step`` more per tick is, by the
    logistic in the mean residual (hand-computed)."""
    p = make_motion_perception(near_threshold=120, near_sensors=[1, 2, 3, 4], floor=0.05)
    bearing = math.radians(SENSOR_ANGLES_DEG[2])
    travel, d = 0.005, 0.030
    got = None
    for tick in range(4):
        ir = np.zeros(8)
        ir[2] = float(ir_response(d))
        odo = np.array([0.2 + travel * tick, 0.5, 0.0])
        got = p.perceive({"ir": ir, "light": np.full(8, 300.0), "odometry": odo}, "go_straight").evidence.soft["receding"]
        if tick < 2:
            assert got == [1.0, 1.0]  # fewer than recede_ticks sightings: uninformative
        d += -travel * math.cos(bearing) + own_step
    z = (own_step - 0.0015) / 0.00075
    yes = 1.0 / (1.0 + math.exp(-z))
    assert got == pytest.approx([0.05 + 1 - yes, 0.05 + yes], abs=1e-6)


def test_receding_reader_beats_the_papers_go_away_against_ground_truth(ground_truth_scores):
    """On ticks with an obstacle in range (same_direction_left, crossing; 3 episodes
    each), khepera-motion's receding evidence tells an obstacle moving away on its own
    from one that does not better than the paper's distance_of_obstacles (balanced
    accuracy; over every scenario 0.76 against 0.43, benchmarks/motion_perception.py)."""
    total, bench = ground_truth_scores
    s = bench.summarise(total, ("away", "not_away"), bench.AWAY_READERS)
    assert s["paper-go_away"]["away_ticks"] > 50
    assert s["motion-receding"]["balanced_accuracy"] >= s["paper-go_away"]["balanced_accuracy"] + 0.05, s


def test_a_reverse_that_does_not_open_the_gap_reads_as_held_from_behind():
    """Backing off from something that follows at the robot's own reversing speed: after
    ``follow_ticks`` ticks of ``back_away`` with the front reading not falling by
    ``follow_margin``, behind_seen is [floor, 1]; a front reading that falls keeps the
    rear sensors' word."""
    def run(fall_per_tick):
        p = make_motion_perception(near_threshold=120, near_sensors=[1, 2, 3, 4], floor=0.05,
                                   follow_ticks=5, follow_margin=30)
        out = []
        for tick in range(9):
            ir = np.zeros(8)
            ir[2] = 400.0 - fall_per_tick * tick
            odo = np.array([0.5 - 0.005 * tick, 0.5, 0.0])  # reversing: the odometry moves
            soft = p.perceive({"ir": ir, "light": np.full(8, 300.0), "odometry": odo}, "back_away").evidence.soft
            out.append(soft["behind_seen"])
        return out

    followed = run(0.0)
    assert all(b[1] < 0.5 for b in followed[:4])          # fewer than follow_ticks ticks of reversing
    assert all(b == pytest.approx([0.05, 1.0]) for b in followed[4:])
    opening = run(10.0)                                   # 50 units over five ticks: the gap opens
    assert all(b[1] < 0.5 for b in opening)


def test_the_paper_turns_act_only_while_nothing_ahead_is_believed_to_move_away():
    """The motion model gates the paper's three turn effects on moving_away = no as
    well as distance_of_obstacles = approach: an obstacle seen moving away the robot's
    way for a few ticks closes the gate, and with nothing more seen it opens again (the
    carried node settles below one half)."""
    from bayesarb.bayesnet import Evidence
    from bayesarb.bias import compute_bias
    from bayesarb_exact.engine import ExactEngine

    model = load_bayesnet("bayesarb:motion_bayes")
    engine = ExactEngine(model)
    engine.reset()
    away, unknown = [0.05, 1.0], [1.0, 1.0]
    rows = [unknown] * 3 + [away] * 4 + [unknown] * 30
    gates = []
    for r in rows:
        post = engine.posteriors(Evidence(soft={"ahead_seen": [0.01, 0.99], "receding": r}))
        _, report = compute_bias(model, post, 1.0)
        turns = [e for e in report if e["node"] in ("left_turn", "right_turn", "go_ahead")]
        assert len(turns) == 3
        expected = (int(np.argmax(post["distance_of_obstacles"])) == 0 and post["moving_away"][0] > post["moving_away"][1])
        assert all(e["gate"] == expected for e in turns)
        gates.append(expected)
    assert gates[:3] == [True] * 3        # nothing known to move away: the paper's turns act
    assert gates[4:7] == [False] * 3      # it keeps moving away: they do not
    assert gates[-20:] == [True] * 20     # no more news: they act again


@pytest.mark.parametrize("own_step, left", [(0.0002, True), (-0.002, False)])
def test_an_obstacle_left_behind_by_a_reverse_reads_sharply_at_the_near_threshold(own_step, left):
    """Reversing from a front obstacle until its reading drops below near_threshold: if
    the range grew by the robot's own reverse travel (own_step ≈ 0, a static cylinder)
    ahead_seen is the logistic of width left_softness / 2 (hand-computed) and stays so
    while it is in sight, also when the robot drives back into it; if it approached on
    its own (own_step < 0: a robot coming head-on, slower than the reverse) ahead_seen
    keeps the perception's softness. Out of sight (at most track_threshold) ends it."""
    p = make_motion_perception(near_threshold=120, softness=50, near_sensors=[1, 2, 3, 4], floor=0.05,
                               left_softness=10, left_margin=0.0)
    bearing = math.radians(SENSOR_ANGLES_DEG[2])
    travel = 0.005                                   # metres reversed per tick
    step = travel * math.cos(bearing) + own_step     # the range's growth per tick
    d_last = float(ir_distance(105.0))
    light = np.full(8, 300.0)

    def tick(value, x, previous):
        ir = np.zeros(8)
        ir[2] = value
        return p.perceive({"ir": ir, "light": light, "odometry": np.array([x, 0.5, 0.0])}, previous).evidence.soft

    def logistic(value, softness):
        near = 0.5 * (1 + math.tanh(0.5 * (value - 120) / (0.5 * softness)))
        return [1 - near, near]

    for k in range(5):                               # the last reading is 105, below near
        value = float(ir_response(d_last - (4 - k) * step))
        soft = tick(value, 0.5 - travel * k, "back_away")
    width = 10 if left else 50
    assert soft["ahead_seen"] == pytest.approx(logistic(value, width), abs=1e-6)
    closer = (d_last - float(ir_distance(150.0))) / math.cos(bearing)  # driven back into it
    again = tick(150.0, 0.5 - travel * 4 + closer + 1e-5, "follow_light")
    assert again["ahead_seen"] == pytest.approx(logistic(150.0, width), abs=1e-6)
    tick(40.0, 0.5 - travel * 4 + closer, "follow_light")     # out of sight: no longer left behind
    assert tick(105.0, 0.5 - travel * 4 + closer, "follow_light")["ahead_seen"] == pytest.approx(logistic(105.0, 50), abs=1e-6)


def test_left_softness_none_keeps_the_perceptions_softness_and_bad_values_are_refused():
    p = make_motion_perception(near_threshold=120, softness=50, left_softness=None)
    assert p.left_softness == 50
    for bad in ({"left_softness": 0}, {"left_softness": -1.0}, {"left_margin": 2.0}):
        with pytest.raises((InputError, ValueError)):
            make_motion_perception(**bad)
