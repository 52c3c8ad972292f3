"""Wall following composed onto other models: ``extends: add_preconditions``, the walls
networks against the networks they extend, the ``motion`` arm (built from the
``motion-nowalls`` arm's model, end to end from the command line), and ``light_blocked`` never holding
where nothing is toward the light."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.arms import build_arm
from bayesarb.bayesnet import load_bayesnet
from bayesarb.behaviornet import load_behavior_network
from bayesarb.control import run_episode
from bayesarb.errors import ModelError
from bayesarb.resources import resolve_model_path
from bayesarb.scenario import load_scenario
from bayesarb_khepera import KheperaPerception
from bayesarb_khepera.sensors import SENSOR_ANGLES_DEG, SENSOR_AXES, light_bearing

ROOT = Path(__file__).resolve().parents[1]


def _bn(name):
    return load_behavior_network(resolve_model_path(name))


def _write(tmp_path, text):
    path = tmp_path / "bn.yaml"
    path.write_text(text)
    return path


# -- extends: add_preconditions -------------------------------------------------------------


def test_add_preconditions_every_module_then_named_ones_without_repeats(tmp_path):
    path = _write(tmp_path, "extends: bayesarb:paper_bn\n"
                            "add_preconditions: {'*': [gate], turn_left: [gate, left_ok], go_straight: [nothing]}\n")
    got = {m.name: m.preconditions for m in load_behavior_network(path).modules}
    assert got == {"follow_light": ("near_light", "nothing", "gate"),
                   "go_straight": ("nothing", "gate"),  # 'nothing' is listed already
                   "turn_left": ("near_obstacle", "shade_area", "gate", "left_ok"),
                   "turn_right": ("near_obstacle", "shade_area", "gate")}


def test_add_preconditions_naming_an_unknown_module_is_an_error_with_its_key(tmp_path):
    path = _write(tmp_path, "extends: bayesarb:paper_bn\nadd_preconditions: {turn_lft: [gate]}\n")
    with pytest.raises(ModelError) as err:
        load_behavior_network(path)
    assert "add_preconditions.turn_lft" in str(err.value) and "turn_left" in str(err.value)
    out = subprocess.run([sys.executable, "-m", "bayesarb", "validate", str(path)], capture_output=True, text=True)
    assert out.returncode == 2 and str(path) in out.stdout + out.stderr
    path = _write(tmp_path, "extends: bayesarb:paper_bn\nadd_preconditions: [gate]\n")
    with pytest.raises(ModelError, match="add_preconditions"):
        load_behavior_network(path)


WALL_PAIRS = [("bayesarb:walls_bn", "bayesarb:paper_bn"), ("bayesarb:motion_walls_bn", "bayesarb:motion_bn")]


@pytest.mark.parametrize("walls, base", WALL_PAIRS)
def test_a_walls_network_is_its_base_plus_an_isolated_wall_follow(walls, base):
    w, b = _bn(walls), _bn(base)
    assert w.parameters == b.parameters and w.goals == b.goals
    assert w.modules[:-1] == b.modules  # every base module unchanged, whatever modules the base has
    wf = w.modules[-1]
    assert (wf.name, wf.preconditions, wf.add, wf.delete) == ("wall_follow", ("light_blocked",), ("light_free",), ())
    # linked to nothing: no other module adds or deletes what it needs or needs what it adds
    assert not {"light_blocked", "light_free"} & {p for m in b.modules for p in (*m.add, *m.delete, *m.preconditions)}
    assert not set(wf.add) & set(w.goals)
    # every base module needs nothing or near_obstacle, which light_blocked replaces
    assert all({"nothing", "near_obstacle"} & set(m.preconditions) for m in b.modules)


_PROPS = ["nothing", "near_obstacle", "near_light", "shade_area", "light_free"]


@settings(max_examples=40, deadline=None)
@given(pair=st.sampled_from(WALL_PAIRS), data=st.data())
def test_while_the_way_is_free_a_walls_network_runs_its_base_tick_for_tick(pair, data):
    """The maes dynamics of the walls network (π scaled by (n-1)/n, as the arms do) and
    of its base, on the same states without light_blocked and the same β: the base's
    modules get the same activation every tick and the same module is selected."""
    from bayesarb.plugins import get_host

    w, b = _bn(pair[0]), _bn(pair[1])
    n = len(w.modules)
    w = w.with_parameters(pi=w.parameters.pi * (n - 1) / n)
    make = get_host().get("dynamics", "maes").factory
    nw, nb = make(w), make(b)
    names = [m.name for m in b.modules]
    for _ in range(data.draw(st.integers(1, 40))):
        state = frozenset(data.draw(st.sets(st.sampled_from(_PROPS))))
        bias = {m: data.draw(st.sampled_from([0.0, 30.0, -30.0, 60.0])) for m in names}
        rw, rb = nw.step(state, bias), nb.step(state, bias)
        assert rw.selected == rb.selected
        assert rw.activation["wall_follow"] == 0.0
        for m in names:
            assert rw.activation[m] == pytest.approx(rb.activation[m], rel=1e-12, abs=1e-12)


def test_light_blocked_takes_the_place_of_nothing_and_near_obstacle():
    p = KheperaPerception(light_blocked=True, blocked_ticks=2)
    ahead = {"ir": np.array([0, 0, 300.0, 300.0, 0, 0, 0, 0]), "light": _light(0)}
    seen = [p.perceive(ahead, "turn_left").propositions for _ in range(3)]
    assert "near_obstacle" in seen[0] and "light_free" in seen[0]
    assert "light_blocked" in seen[2] and not {"nothing", "near_obstacle", "light_free"} & seen[2]
    assert "obstacle_front" in seen[2]  # the sector propositions stay


@pytest.mark.parametrize("walls, base", [("bayesarb:walls_bayes", "bayesarb:paper_bayes"),
                                         ("bayesarb:motion_walls_bayes", "bayesarb:motion_bayes")])
def test_a_walls_bayesian_network_reads_wall_follow_as_go_straight(walls, base):
    w, b = load_bayesnet(resolve_model_path(walls)), load_bayesnet(resolve_model_path(base))
    wd, bd = w.to_dict(), b.to_dict()
    prev_b = next(n for n in bd["nodes"] if n["name"] == "previous_behavior")["states"]
    prev_w = next(n for n in wd["nodes"] if n["name"] == "previous_behavior")["states"]
    assert prev_w == [*prev_b, "wall_follow"]
    assert [n["name"] for n in wd["nodes"]] == [n["name"] for n in bd["nodes"]]
    assert wd.get("effects") == bd.get("effects")
    k = prev_b.index("go_straight")
    children = 0
    for nw, nb in zip(wd["nodes"], bd["nodes"]):
        parents = list(nb.get("parents") or [])
        if "previous_behavior" not in parents:
            continue
        children += 1
        axis = parents.index("previous_behavior")
        cw, cb = np.asarray(nw["cpt"]), np.asarray(nb["cpt"])
        np.testing.assert_allclose(np.take(cw, range(len(prev_b)), axis=axis), cb)
        np.testing.assert_allclose(np.take(cw, [len(prev_b)], axis=axis), np.take(cb, [k], axis=axis))
    assert children > 0


# -- the motion arm: the motion-aware model plus wall following ----------------------------


def test_the_motion_noevade_arm_is_the_nowalls_arm_plus_wall_following():
    s = load_scenario(ROOT / "scenarios/walls/report_0.yaml")
    motion, composed = build_arm(s, "motion-nowalls"), build_arm(s, "motion-noevade")
    try:
        m, c = motion.scenario.controller, composed.scenario.controller
        assert (c.perception, c.engine, c.engine_options) == (m.perception, m.engine, m.engine_options)
        assert c.perception_params == {**m.perception_params, "light_blocked": True,
                                       "behaviors": [*m.perception_params.get("behaviors", []), "wall_follow"]}
        assert composed.module_names == [*motion.module_names, "wall_follow"]
        n = len(composed.module_names)
        assert composed.spec.parameters.pi == pytest.approx(motion.spec.parameters.pi * (n - 1) / n)
        assert composed.bias == motion.bias == "bayes"
        assert "light_blocked" in composed.perception.propositions
    finally:
        motion.close()
        composed.close()


def test_the_motion_arms_run_end_to_end(tmp_path):
    out = subprocess.run([sys.executable, "-m", "bayesarb", "compare", str(ROOT / "scenarios/walls/report_0.yaml"),
                          "--arms", "motion-nowalls,motion", "--reference", "motion-nowalls", "--trials", "2", "--no-progress",
                          "--jobs", "1", "--set", "time_limit=5", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "motion-nowalls" in out.stdout and "seed" in out.stdout
    rows = (tmp_path / "r" / "trials.jsonl").read_text().splitlines()
    assert len(rows) == 4


def test_the_motion_arm_is_the_noevade_arm_plus_evade():
    """The khepera-evade perception (the same parameters, plus the pen, the wheels and the
    step from the scenario), the evade module, and π scaled so that the two idle modules
    leave the others as in the network without them."""
    s = load_scenario(ROOT / "scenarios/walls/report_0.yaml")
    base, composed = build_arm(s, "motion-noevade"), build_arm(s, "motion")
    try:
        b, c = base.scenario.controller, composed.scenario.controller
        assert (b.perception, c.perception) == ("khepera-motion", "khepera-evade")
        # the pens' cone IR sensing is not the filter's two-ray model: the arm does not evade there
        extra = {"tracking": False, "arena": [s.arena.width, s.arena.height],
                 "walls": [[a[0], a[1], z[0], z[1]] for a, z in s.arena.walls],
                 "max_speed": s.robot.max_speed, "wheel_distance": s.robot.wheel_distance,
                 "control_step": s.control_step}
        assert extra["walls"], "a pen with inner walls: the perception must be told them"
        want = {**b.perception_params, **extra}
        want["behaviors"] = [*b.perception_params["behaviors"][:-1], "evade", "wall_follow"]
        assert c.perception_params == want
        assert composed.module_names == [*base.module_names, "evade"]
        n = len(composed.module_names)
        nowalls = build_arm(s, "motion-nowalls")
        assert composed.spec.parameters.pi == pytest.approx(nowalls.spec.parameters.pi * (n - 2) / n)
        nowalls.close()
        assert "contact_predicted" in composed.perception.propositions
    finally:
        base.close()
        composed.close()


@pytest.mark.parametrize("ir, tracking", [({}, True), ({"cone": True, "aperture_deg": 22.5}, False),
                                          ({"rays": 3}, False), ({"aperture_deg": 10.0}, False),
                                          ({"rays": 2, "aperture_deg": 15.0}, True)])
def test_the_motion_arm_tracks_only_with_the_ir_sensing_its_filter_models(ir, tracking):
    import json

    s = load_scenario(ROOT / "scenarios/paper.yaml", [f"sensors.ir.params.{k}={json.dumps(v)}" for k, v in ir.items()])
    arm = build_arm(s, "motion")
    try:
        assert arm.scenario.controller.perception_params["tracking"] is tracking
        assert arm.perception.tracking is tracking
    finally:
        arm.close()


def test_on_a_trial_without_evading_the_motion_arm_runs_the_noevade_arm_tick_for_tick():
    s = load_scenario(ROOT / "scenarios/paper.yaml")
    a, b = run_episode(s, seed=3, arm="motion", trace=True), run_episode(s, seed=3, arm="motion-noevade", trace=True)
    assert "evade" not in a.summary["behaviors"]
    assert [r["selected"] for r in a.trace] == [r["selected"] for r in b.trace]
    assert [r["pose"] for r in a.trace] == [r["pose"] for r in b.trace]


# -- light_blocked where nothing is toward the light --------------------------------------


def _light(bearing_deg):
    return np.array([500.0 + 400.0 * max(0.0, float(np.cos(np.radians(a - bearing_deg)))) for a in SENSOR_ANGLES_DEG])


@settings(max_examples=60, deadline=None)
@given(bearing=st.floats(-180.0, 180.0), ticks=st.lists(st.lists(st.floats(0.0, 1023.0), min_size=8, max_size=8),
                                                      min_size=1, max_size=120),
       blocked_ticks=st.integers(0, 30), data=st.data())
def test_light_blocked_holds_exactly_when_an_obstacle_has_been_toward_the_light_long_enough(bearing, ticks,
                                                                                          blocked_ticks, data):
    """Against a plain count: +1 on a tick with a reading above presence within 60° of
    the light's bearing, -1 otherwise, unchanged on a tick after back_away, between 0 and
    2 * blocked_ticks; before any wall is followed light_blocked holds iff such a reading
    is there now and the count has reached blocked_ticks. With nothing toward the light
    it never holds."""
    p = KheperaPerception(light_blocked=True, blocked_ticks=blocked_ticks, behaviors=["back_away"])
    light = _light(bearing)
    b = light_bearing(light)
    count = 0
    for ir in ticks:
        previous = data.draw(st.sampled_from(["go_straight", "turn_left", "back_away"]))
        toward = any(v > 100.0 and np.cos(a - b) >= np.cos(np.radians(60.0)) - 1e-12
                     for v, a in zip(ir, SENSOR_AXES))
        if previous != "back_away":  # a tick of backing off leaves the count as it was
            count = min(count + 1, 2 * blocked_ticks) if toward else max(count - 1, 0)
        props = p.perceive({"ir": np.asarray(ir), "light": light}, previous).propositions
        assert ("light_blocked" in props) == (toward and count >= blocked_ticks)
        assert ("light_free" in props) != ("light_blocked" in props)


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), arm=st.sampled_from(["walls", "motion"]))
def test_in_an_open_pen_with_nothing_toward_the_light_wall_follow_never_runs(seed, arm):
    """The paper's pen without cylinders or moving robots: only the outer walls, which
    the robot meets only at the goal."""
    s = load_scenario(ROOT / "scenarios/paper.yaml",
                      overrides=["static_obstacles.count=0", "moving_obstacles=[]", "time_limit=20"])
    result = run_episode(s, seed=seed, arm=arm)
    assert result.summary["outcome"] == "success"
    assert "wall_follow" not in result.summary["behaviors"]


@pytest.mark.parametrize("arm, base", [("walls", "proposed"), ("motion-noevade", "motion-nowalls")])
def test_on_the_paper_pen_a_wall_following_arm_runs_its_base_arm_tick_for_tick(arm, base):
    """Cylinders and wandering robots, nothing wall-like toward the light: the same
    selections, commands and poses, tick for tick (seed 3 of paper.yaml)."""
    s = load_scenario(ROOT / "scenarios/paper.yaml")
    a, b = run_episode(s, seed=3, arm=arm, trace=True), run_episode(s, seed=3, arm=base, trace=True)
    assert [r["selected"] for r in a.trace] == [r["selected"] for r in b.trace]
    assert [r["pose"] for r in a.trace] == [r["pose"] for r in b.trace]
    assert a.summary["outcome"] == b.summary["outcome"]
