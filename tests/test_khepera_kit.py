"""The Khepera kit: sensors, noise, behaviors, motions and the perception's contract."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bayesarb.bayesnet import Evidence
from bayesarb.errors import InputError, UnknownNameError
from bayesarb.interfaces import MotorCommand, Pose
from bayesarb.plugins import get_host
from bayesarb.testing.world import arena_scenario
from bayesarb_khepera import EVIDENCE_NODES, PROPOSITIONS, SENSOR_ANGLES_DEG, ir_response
from bayesarb_khepera.perception import KheperaPerception
from bayesarb_kinematic import KinematicWorld

R = 0.035
HOST = get_host()


def sensor(name, **kw):
    return HOST.get("sensor", name).factory(**kw)


def facing_east_wall(gap, heading=0.0):
    """A world with the robot's front edge ``gap`` metres from the east wall."""
    s = arena_scenario(static_obstacles={"positions": []}, moving_obstacles=[],
                       robot={"start": {"x": 1.0 - R - gap, "y": 0.5, "heading": heading}},
                       goal={"x": 0.1, "y": 0.1, "radius": 0.05})
    return KinematicWorld(s)


# -- IR --------------------------------------------------------------------------------


def test_ir_table_shape():
    assert ir_response(0.0) == pytest.approx(1023.0)
    d = np.linspace(0.0, 0.05, 501)
    v = ir_response(d)
    assert np.all(np.diff(v) < 0)
    assert ir_response(0.05) == 0.0 and ir_response(0.07) == 0.0 and ir_response(np.inf) == 0.0


@given(g1=st.floats(0.0, 0.08), g2=st.floats(0.0, 0.08))
def test_ir_readings_fall_monotonically_with_distance_and_vanish_beyond_50_mm(g1, g2):
    ir = sensor("ir", noise=0.0)
    rng = np.random.default_rng(0)
    near, far = sorted((g1, g2))
    a = ir.read(facing_east_wall(near), rng)
    b = ir.read(facing_east_wall(far), rng)
    # sensors 2 and 3 (±10°) face the wall; the ray at -7.5°/+7.5° offsets reaches it at
    # gap / cos(2.5°) or so from the edge: monotone in the gap either way
    assert a[2] >= b[2] and a[3] >= b[3]
    if near < far - 1e-6 and near < 0.045:
        assert a[2] > b[2]
    if near > 0.0501:
        assert np.all(a == 0.0)
    # the rear sensors never see the east wall
    assert a[6] == 0.0 and a[7] == 0.0


def test_ir_placement_left_front_right_rear():
    ir = sensor("ir", noise=0.0)
    rng = np.random.default_rng(0)
    # heading north puts the east wall on the robot's right (sensors 4 and 5)
    r = ir.read(facing_east_wall(0.01, heading=math.pi / 2), rng)
    assert r[5] > 500 and r[0] == 0 and r[1] == 0 and r[2] == 0
    # heading south puts it on the left (sensors 0 and 1)
    r = ir.read(facing_east_wall(0.01, heading=-math.pi / 2), rng)
    assert r[0] > 500 and r[5] == 0 and r[4] == 0
    # heading west puts it behind (sensors 6 and 7)
    r = ir.read(facing_east_wall(0.01, heading=math.pi), rng)
    assert r[6] > 200 and r[7] > 200 and r[2] == 0 and r[3] == 0
    assert SENSOR_ANGLES_DEG == (90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 160.0, -160.0)


def test_ir_at_contact_reads_about_full_scale():
    ir = sensor("ir", noise=0.0)
    r = ir.read(facing_east_wall(0.0), np.random.default_rng(0))
    assert r[2] > 1000 and r[3] > 1000


class _WallAhead:
    """A bare world (no robot radius, no light): one wall at x = 1, the robot at
    (0.94, 0.5) facing it. Rays report their distance to the wall."""

    robot_pose = Pose(0.94, 0.5, 0.0)

    def ray_distances(self, origins, angles, max_range, exclude="robot"):
        out = []
        for (x, _), a in zip(np.asarray(origins), np.asarray(angles)):
            d = (1.0 - x) / math.cos(a) if math.cos(a) > 0 else math.inf
            out.append(d if d <= max_range else math.inf)
        return np.array(out)


def test_sensors_check_what_the_world_offers():
    from bayesarb.errors import PluginError
    from bayesarb.interfaces import LightField, RobotBlindRays, RobotBody

    world = _WallAhead()
    # no RobotBody: the sensors sit on the Khepera II's 35 mm rim, so sensor 2 (10° left)
    # is 0.06 - 0.035 cos(10°) short of the wall; its two rays point 7.5° either side of
    # its axis, the nearer at 2.5° from the wall's normal
    ir = sensor("ir", noise=0.0)
    nearest = (0.06 - R * math.cos(math.radians(10))) / math.cos(math.radians(10 - 7.5))
    assert ir.distances(world)[2] == pytest.approx(nearest, rel=1e-9)
    # no LightField: the light sensor says what is missing, once, when it meets the world
    with pytest.raises(PluginError, match="LightField"):
        sensor("light", noise=0.0).read(world, np.random.default_rng(0))
    kinematic = facing_east_wall(0.01)
    assert all(isinstance(kinematic, cap) for cap in (RobotBody, RobotBlindRays, LightField))
    assert not any(isinstance(world, cap) for cap in (RobotBody, RobotBlindRays, LightField))


@given(noise=st.floats(0.0, 0.2), seed=st.integers(0, 2**32 - 1), model=st.sampled_from(["uniform", "gaussian"]),
       gap=st.floats(0.0, 0.06))
def test_noise_stays_within_its_bound_and_is_reproducible(noise, seed, model, gap):
    w = facing_east_wall(gap)
    for name in ("ir", "light"):
        clean = sensor(name, noise=0.0).read(w, np.random.default_rng(0))
        s = sensor(name, noise=noise, noise_model=model)
        a = s.read(w, np.random.default_rng(seed))
        b = s.read(w, np.random.default_rng(seed))
        assert np.array_equal(a, b)
        assert np.all(np.abs(a - clean) <= noise * 1023.0 + 1e-9)
        assert np.all((a >= 0) & (a <= 1023.0))


def test_noise_is_actually_applied():
    w = facing_east_wall(0.02)
    a = sensor("ir", noise=0.05).read(w, np.random.default_rng(1))
    clean = sensor("ir", noise=0.0).read(w, np.random.default_rng(1))
    assert not np.array_equal(a, clean)


def test_sensor_parameters_are_checked():
    with pytest.raises(UnknownNameError, match="did you mean 'rays'"):
        sensor("ir", noise=0.05, rayz=3)
    with pytest.raises(InputError, match="noise"):
        sensor("light", noise=2.0)


def test_light_sensor_brighter_toward_the_light():
    s = arena_scenario(static_obstacles={"positions": []}, moving_obstacles=[],
                       robot={"start": {"x": 0.3, "y": 0.5, "heading": 0.0}},
                       goal={"x": 0.9, "y": 0.5, "radius": 0.1})
    w = KinematicWorld(s)
    li = sensor("light", noise=0.0).read(w, np.random.default_rng(0))
    assert li.argmax() in (2, 3) and li[2] > li[0] > li[6]
    w.set_robot_pose(0.9, 0.5, 0.0)
    assert np.all(sensor("light", noise=0.0).read(w, np.random.default_rng(0)) == 1023.0)


# -- behaviors ------------------------------------------------------------------------------


def behavior(name):
    return HOST.get("behavior", name).factory()


def test_behavior_commands():
    assert behavior("go_straight").command({}, 0.12) == MotorCommand(0.12, 0.12)
    left, right = behavior("turn_left").command({}, 0.12), behavior("turn_right").command({}, 0.12)
    assert left.right > 0 > left.left and right.left > 0 > right.right
    assert left.left == right.right and left.right == right.left  # mirror images
    for b in ("go_straight", "turn_left", "turn_right", "follow_light"):
        cls = behavior(b)
        assert cls.name == b and isinstance(cls.preconditions, tuple)


@given(bearing=st.sampled_from(range(8)), base=st.floats(0, 400))
def test_follow_light_steers_toward_the_brightest_sensor(bearing, base):
    light = np.full(8, base)
    light[bearing] = base + 500
    cmd = behavior("follow_light").command({"light": light}, 0.12)
    a = SENSOR_ANGLES_DEG[bearing]
    turn = cmd.right - cmd.left
    if a > 0:
        assert turn > 0
    elif a < 0:
        assert turn < 0
    assert max(abs(cmd.left), abs(cmd.right)) <= 0.12 + 1e-12
    if abs(a) <= 10:
        assert cmd.left + cmd.right > 0.1  # mostly forward


@given(st.lists(st.floats(0, 1023), min_size=8, max_size=8), st.sampled_from(range(8)), st.floats(1, 600))
def test_light_bearing_is_the_weighted_circular_mean(light, brightest, extra):
    from bayesarb_khepera.sensors import light_bearing

    x = np.array(light)
    w = x - x.min()
    rad = np.radians(SENSOR_ANGLES_DEG)
    # by hand: the angle of the sum of the sensor directions, each weighted by its excess
    want = 0.0 if w.sum() <= 0 else math.atan2(sum(w * np.sin(rad)), sum(w * np.cos(rad)))
    assert light_bearing(x) == pytest.approx(want, abs=1e-12)
    assert light_bearing(list(light)) == light_bearing(x)
    one = np.full(8, light[0])
    assert light_bearing(one) == 0.0  # every reading equal
    one[brightest] += extra  # one sensor brighter than the rest: its own direction
    assert light_bearing(one) == pytest.approx(rad[brightest], abs=1e-12)
    with pytest.raises(ValueError, match="eight"):
        light_bearing(x[:7])


# -- perception --------------------------------------------------------------------------


def perceive(p, ir, light=None, prev="go_straight"):
    light = np.zeros(8) if light is None else light
    return p.perceive({"ir": np.asarray(ir, float), "light": np.asarray(light, float)}, prev)


def test_propositions_on_constructed_readings():
    p = KheperaPerception()
    out = perceive(p, np.zeros(8))
    assert out.propositions == {"nothing", "shade_area"}
    out = perceive(p, [0, 600, 0, 0, 0, 0, 0, 0], np.full(8, 300))
    assert out.propositions == {"near_obstacle", "obstacle_left", "near_light", "shade_area"}
    out = perceive(p, [0, 0, 0, 300, 0, 0, 0, 900], np.full(8, 950))
    assert out.propositions == {"near_obstacle", "obstacle_front", "obstacle_rear", "near_light", "at_goal_light"}
    out = perceive(p, [0, 0, 0, 0, 250, 0, 0, 0])
    assert "obstacle_right" in out.propositions
    assert set().union(*(perceive(KheperaPerception(), np.full(8, v), np.full(8, v)).propositions
                         for v in (0, 500, 1000))) <= set(PROPOSITIONS)


def test_evidence_matches_the_contract():
    p = KheperaPerception()
    for ir in (np.zeros(8), np.full(8, 1023.0), np.array([900, 0, 0, 0, 0, 0, 0, 0.0])):
        ev = perceive(p, ir).evidence
        assert isinstance(ev, Evidence)
        assert set(ev.soft) | set(ev.hard) == set(EVIDENCE_NODES)
        assert set(ev.hard) == {"previous_behavior"}
        for node, vec in ev.soft.items():
            assert len(vec) == len(EVIDENCE_NODES[node])
            assert all(0 < x for x in vec), node  # soft: never rules a state out
    assert perceive(p, np.zeros(8), prev="turn_left").evidence.hard == {"previous_behavior": "turn_left"}
    assert perceive(p, np.zeros(8), prev=None).evidence.hard == {"previous_behavior": "none"}
    assert perceive(p, np.zeros(8), prev="dance").evidence.hard == {"previous_behavior": "none"}


@given(x=st.floats(0, 1023), y=st.floats(0, 1023))
def test_distance_likelihood_rises_with_the_reading_but_never_becomes_certain(x, y):
    p = KheperaPerception()
    lo, hi = sorted((x, y))
    a = np.asarray(perceive(p, np.full(8, lo)).evidence.soft["distance0"])
    b = np.asarray(perceive(p, np.full(8, hi)).evidence.soft["distance0"])
    pa, pb = a[0] / a.sum(), b[0] / b.sum()  # posterior P(near) under the 1/2 prior
    assert pb >= pa - 1e-12
    assert 0.0 < pa < 1.0 and 0.0 < pb < 1.0
    if hi > 400:
        assert pb > 0.8
    if lo < 100:
        assert pa < 0.2


def test_approach_and_go_away_from_the_trend():
    p = KheperaPerception()
    for v in (150, 300, 450, 600):
        ev = perceive(p, [0, 0, v, v, 0, 0, 0, 0]).evidence
    a = ev.soft["distance_of_obstacles"]
    assert a[0] > a[1]
    p.reset()
    for v in (600, 450, 300, 150):
        ev = perceive(p, [0, 0, v, v, 0, 0, 0, 0]).evidence
    a = ev.soft["distance_of_obstacles"]
    assert a[1] > a[0]
    p.reset()
    for _ in range(4):
        ev = perceive(p, np.zeros(8)).evidence
    assert ev.soft["distance_of_obstacles"] == [1.0, 1.0]  # nothing seen: no information


def _argmax(vec):
    return int(np.argmax(vec))


def test_direction_change_front_to_left_and_rear_to_left():
    p = KheperaPerception(window=3)
    front, left, rear, right = ([0, 0, 700, 700, 0, 0, 0, 0], [700, 700, 0, 0, 0, 0, 0, 0],
                                [0, 0, 0, 0, 0, 0, 700, 700], [0, 0, 0, 0, 700, 700, 0, 0])
    states = EVIDENCE_NODES
    for seq, node, want in [
        ([front, front, left, left], "left_object", "front2left"),
        ([rear, rear, left, left], "left_object", "rear2left"),
        ([left, left, left, left], "left_object", "left"),
        ([front, front, front, front], "left_object", "none"),
        ([front, right, right, right], "right_object", "front2right"),
        ([rear, rear, rear, right], "right_object", "rear2right"),
        ([left, left, front, front], "front_object", "left2front"),
        ([right, right, front, front], "front_object", "right2front"),
        ([left, left, rear, rear], "rear_object", "left2rear"),
        ([right, right, rear, rear], "rear_object", "right2rear"),
        ([rear, rear, rear, rear], "rear_object", "rear"),
    ]:
        p.reset()
        for ir in seq:
            ev = perceive(p, ir).evidence
        assert states[node][_argmax(ev.soft[node])] == want, (node, want, ev.soft[node])


def test_perception_parameters_are_checked():
    with pytest.raises(UnknownNameError, match="did you mean 'window'"):
        HOST.get("perception", "khepera").factory(windw=3)
    with pytest.raises(InputError, match="window"):
        HOST.get("perception", "khepera").factory(window=0)


# -- motions ----------------------------------------------------------------------------------


def test_waypoints_visit_the_points_in_order_and_stop():
    s = arena_scenario(static_obstacles={"positions": []}, goal={"x": 0.95, "y": 0.95, "radius": 0.02},
                       robot={"start": {"x": 0.9, "y": 0.1, "heading": 0.0}},
                       moving_obstacles=[{"name": "w", "motion": "waypoints", "speed": 0.1,
                                          "start": {"x": 0.2, "y": 0.2, "heading": 0.0},
                                          "params": {"points": [[0.6, 0.2], [0.6, 0.6], [0.2, 0.6]]}}])
    w = KinematicWorld(s)
    visited = []
    for _ in range(250):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        assert not ev
        p = obs.obstacles["w"]
        for i, q in enumerate([(0.6, 0.2), (0.6, 0.6), (0.2, 0.6)]):
            if math.hypot(p.x - q[0], p.y - q[1]) < 0.006 and (not visited or visited[-1] != i):
                visited.append(i)
    assert visited == [0, 1, 2]
    p = obs.obstacles["w"]
    assert math.hypot(p.x - 0.2, p.y - 0.6) < 0.006


def test_straight_turns_back_at_walls():
    s = arena_scenario(static_obstacles={"positions": []}, goal={"x": 0.95, "y": 0.95, "radius": 0.02},
                       robot={"start": {"x": 0.5, "y": 0.1, "heading": 0.0}},
                       moving_obstacles=[{"name": "s", "motion": "straight", "speed": 0.1,
                                          "start": {"x": 0.5, "y": 0.5, "heading": 0.0}}])
    w = KinematicWorld(s)
    xs = []
    for _ in range(300):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        assert not [e for e in ev if e.kind == "collision"]
        xs.append(obs.obstacles["s"].x)
        assert obs.obstacles["s"].y == pytest.approx(0.5, abs=1e-6)
    xs = np.array(xs)
    assert xs.max() > 0.9 and xs.min() < 0.1  # it went to the east wall and back to the west


def test_motion_parameters_are_checked():
    with pytest.raises(UnknownNameError, match="did you mean 'points'"):
        HOST.get("motion", "waypoints").factory(speed=0.1, pointz=[[0, 0]])
    with pytest.raises(InputError, match="points"):
        HOST.get("motion", "waypoints").factory(speed=0.1)
