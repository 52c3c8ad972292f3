"""The kinematic world against hand geometry, closed-form kinematics and brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.episode import EpisodeRules
from bayesarb.errors import UnknownNameError
from bayesarb.interfaces import MotorCommand
from bayesarb.testing.world import arena_scenario
from bayesarb_kinematic import KinematicWorld

R = 0.035  # robot radius
TOP = 0.12


def empty(**kw):
    """An empty 1 m pen with the robot parked in the middle (moved by the tests)."""
    doc = {"static_obstacles": {"positions": []}, "moving_obstacles": [],
           "robot": {"start": {"x": 0.5, "y": 0.5, "heading": 0.0}}, "goal": {"x": 0.95, "y": 0.95, "radius": 0.02},
           "time_limit": 1000.0}
    doc.update(kw)
    return arena_scenario(**doc)


def drive(world, cmd, steps):
    events = []
    for _ in range(steps):
        obs, ev = world.step(cmd)
        events += ev
        if any(e.kind == "collision" and e.body == "robot" for e in ev):
            break
    return obs, events


# -- differential drive -------------------------------------------------------------


@given(vl=st.floats(-0.2, 0.2), vr=st.floats(-0.2, 0.2), h0=st.floats(-math.pi, math.pi),
       steps=st.integers(1, 5))
def test_differential_drive_follows_the_closed_form_arc(vl, vr, h0, steps):
    w = KinematicWorld(empty(robot={"start": {"x": 0.5, "y": 0.5, "heading": h0}}))
    for _ in range(steps):
        obs, ev = w.step(MotorCommand(vl, vr))
    assert not ev
    # closed form about the instantaneous centre of curvature, with the clipped speeds
    l, r = np.clip(vl, -TOP, TOP), np.clip(vr, -TOP, TOP)
    L, t = 0.053, steps * 0.1
    v, om = (l + r) / 2, (r - l) / L
    if abs(om) < 1e-9:
        x, y, h = 0.5 + v * t * math.cos(h0), 0.5 + v * t * math.sin(h0), h0
    else:
        Rc = v / om
        cx, cy = 0.5 - Rc * math.sin(h0), 0.5 + Rc * math.cos(h0)
        h = h0 + om * t
        x, y = cx + Rc * math.sin(h), cy - Rc * math.cos(h)
    assert obs.robot.x == pytest.approx(x, abs=1e-9)
    assert obs.robot.y == pytest.approx(y, abs=1e-9)
    assert math.cos(obs.robot.heading - h) == pytest.approx(1.0, abs=1e-9)
    assert obs.time == pytest.approx(t)


# -- collisions -----------------------------------------------------------------------


def first_contact_straight(x, y, h, cylinders, r=R, size=1.0):
    """Brute force: the first distance along a straight line at which the disc touches
    a wall or a cylinder, sampled every 10 µm, and what it touches."""
    s = np.arange(0.0, 1.5, 1e-5)
    px, py = x + s * math.cos(h), y + s * math.sin(h)
    hits = {"wall:west": px - r < 0, "wall:east": px + r > size, "wall:south": py - r < 0,
            "wall:north": py + r > size}
    for name, (cx, cy, cr) in cylinders.items():
        hits[name] = np.hypot(px - cx, py - cy) < r + cr
    firsts = {name: s[np.argmax(m)] for name, m in hits.items() if m.any()}
    name = min(firsts, key=firsts.get)
    return name, firsts[name], firsts


@given(x=st.floats(0.05, 0.95), y=st.floats(0.05, 0.95), h=st.floats(-math.pi, math.pi),
       cx=st.floats(0.1, 0.9), cy=st.floats(0.1, 0.9))
def test_robot_at_top_speed_stops_at_the_first_body_it_touches(x, y, h, cx, cy):
    if math.hypot(x - cx, y - cy) < R + 0.05 + 0.001 or math.hypot(x - 0.95, y - 0.95) < 0.02:
        return  # a start inside the cylinder or the goal area is refused by the scenario loader
    w = KinematicWorld(empty(static_obstacles={"positions": [[cx, cy]], "radius": 0.05},
                             robot={"start": {"x": x, "y": y, "heading": h}}))
    obs, events = drive(w, MotorCommand(1.0, 1.0), 200)  # clipped to the top speed
    hits = [e for e in events if e.kind == "collision"]
    assert len(hits) >= 1 and hits[0].body == "robot"
    expect, dist, firsts = first_contact_straight(x, y, h, {"cylinder0": (cx, cy, 0.05)})
    travelled = math.hypot(obs.robot.x - x, obs.robot.y - y)
    assert travelled == pytest.approx(dist, abs=2e-5)
    # the body named is the one touched first (any of them when a corner makes a tie)
    tied = {n for n, f in firsts.items() if f <= dist + 2e-5}
    assert hits[0].other in tied
    # never inside anything
    p = obs.robot
    assert R - 1e-9 <= p.x <= 1 - R + 1e-9 and R - 1e-9 <= p.y <= 1 - R + 1e-9
    assert math.hypot(p.x - cx, p.y - cy) >= R + 0.05 - 1e-9
    # pushing on keeps it there, with a collision each step
    obs2, ev2 = w.step(MotorCommand(TOP, TOP))
    assert any(e.kind == "collision" and e.body == "robot" for e in ev2)
    assert math.hypot(obs2.robot.x - p.x, obs2.robot.y - p.y) < 1e-6


@given(x=st.floats(0.1, 0.9), y=st.floats(0.1, 0.9), h=st.floats(-math.pi, math.pi),
       turn=st.floats(-0.12, 0.12))
def test_arcs_into_walls_never_end_inside(x, y, h, turn):
    if math.hypot(x - 0.5, y - 0.5) < R + 0.031:
        return
    w = KinematicWorld(empty(static_obstacles={"positions": [[0.5, 0.5]], "radius": 0.03},
                             robot={"start": {"x": x, "y": y, "heading": h}}))
    for _ in range(300):
        obs, ev = w.step(MotorCommand(TOP, TOP - abs(turn) * 0.05))  # turning radius > 1 m
        ev = [e for e in ev if e.kind == "collision"]
        p = obs.robot
        assert R - 1e-9 <= p.x <= 1 - R + 1e-9 and R - 1e-9 <= p.y <= 1 - R + 1e-9
        assert math.hypot(p.x - 0.5, p.y - 0.5) >= R + 0.03 - 1e-9
        if ev:
            assert ev[0].kind == "collision" and ev[0].other in {"wall:south", "wall:east", "wall:north",
                                                                 "wall:west", "cylinder0"}
            break
    else:
        pytest.fail("no collision while circling in a 1 m pen for 30 s")


@given(y=st.floats(0.2, 0.8), off=st.floats(-0.069, 0.069), h=st.floats(-0.3, 0.3))
def test_robot_hits_a_parked_robot_disc_exactly(y, off, h):
    s = empty(robot={"start": {"x": 0.2, "y": y, "heading": h}},
              moving_obstacles=[{"name": "parked", "motion": "still", "speed": 0.0,
                                 "start": {"x": 0.6, "y": y + off, "heading": 0.0}}])
    w = KinematicWorld(s)
    obs, events = drive(w, MotorCommand(TOP, TOP), 100)
    hits = [e for e in events if e.kind == "collision"]
    q = obs.obstacles["parked"]
    gap = math.hypot(obs.robot.x - q.x, obs.robot.y - q.y)
    assert gap >= 2 * R - 1e-9
    # brute-force: does the straight path come within 2R of the parked disc before a wall?
    name, dist, firsts = first_contact_straight(0.2, y, h, {"robot:parked": (0.6, y + off, R)})
    assert hits and hits[0].body == "robot"
    assert hits[0].other in {n for n, f in firsts.items() if f <= dist + 2e-5}
    assert math.hypot(obs.robot.x - 0.2, obs.robot.y - y) == pytest.approx(dist, abs=2e-5)


def test_moving_obstacle_running_into_the_robot_is_a_robot_collision():
    s = empty(robot={"start": {"x": 0.5, "y": 0.5, "heading": 0.0}},
              moving_obstacles=[{"name": "runner", "motion": "waypoints", "speed": 0.1,
                                 "start": {"x": 0.2, "y": 0.5, "heading": 0.0}, "params": {"points": [[0.9, 0.5]]}}])
    w = KinematicWorld(s)
    for _ in range(50):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        if ev:
            break
    assert [(e.kind, e.body, e.other) for e in ev] == [("collision", "robot", "robot:runner")]
    assert obs.obstacles["runner"].x == pytest.approx(0.5 - 2 * R, abs=1e-6)
    assert obs.done


def test_obstacles_colliding_with_each_other_report_their_own_events_and_never_overlap():
    s = empty(robot={"start": {"x": 0.5, "y": 0.15, "heading": 0.0}},
              moving_obstacles=[
                  {"name": "a", "motion": "straight", "speed": 0.1, "start": {"x": 0.2, "y": 0.6, "heading": 0.0}},
                  {"name": "b", "motion": "straight", "speed": 0.1, "start": {"x": 0.8, "y": 0.6, "heading": math.pi}}])
    w = KinematicWorld(s)
    seen = []
    for _ in range(200):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        seen += ev
        a, b = obs.obstacles["a"], obs.obstacles["b"]
        assert math.hypot(a.x - b.x, a.y - b.y) >= 2 * R - 1e-9
    pair = {(e.body, e.other) for e in seen if e.kind == "collision"}
    assert ("a", "robot:b") in pair and ("b", "robot:a") in pair
    assert not any(e.body == "robot" for e in seen if e.kind == "collision")
    # they turned back and drove apart again
    a, b = obs.obstacles["a"], obs.obstacles["b"]
    assert math.hypot(a.x - b.x, a.y - b.y) > 2 * R + 0.05


# -- rays -------------------------------------------------------------------------------


def test_ray_distances_against_hand_geometry():
    s = empty(static_obstacles={"positions": [[0.8, 0.5]], "radius": 0.05},
              robot={"start": {"x": 0.5, "y": 0.5, "heading": 0.0}},
              moving_obstacles=[{"name": "other", "motion": "still", "speed": 0.0,
                                 "start": {"x": 0.5, "y": 0.2, "heading": 0.0}}],
              arena={"width": 1.0, "height": 1.0, "walls": [[[0.1, 0.9], [0.9, 0.9]]]})
    w = KinematicWorld(s)
    o = np.array([[0.5, 0.5]] * 6)
    a = np.array([0.0, math.pi, math.pi / 2, -math.pi / 2, math.pi / 4, 3 * math.pi / 4])
    d = w.ray_distances(o, a, 2.0, exclude="robot")
    assert d[0] == pytest.approx(0.8 - 0.05 - 0.5)               # cylinder's near side
    assert d[1] == pytest.approx(0.5)                             # west wall
    assert d[2] == pytest.approx(0.4)                             # inner wall at y = 0.9
    assert d[3] == pytest.approx(0.3 - R)                         # the parked robot's disc
    assert d[4] == pytest.approx(0.4 * math.sqrt(2))              # inner wall at 45°
    assert d[5] == pytest.approx(0.4 * math.sqrt(2))
    # robots ignored: the ray down reaches the south wall
    d2 = w.ray_distances(o[:4], a[:4], 2.0, exclude="robot", include_robots=False)
    assert d2[3] == pytest.approx(0.5)
    # range cut-off and origin inside a disc
    assert np.isinf(w.ray_distances(o[:1], a[:1], 0.2)[0])
    assert w.ray_distances(np.array([[0.8, 0.5]]), np.array([1.0]), 1.0)[0] == 0.0
    # the sensor's own body is excluded, another's is not
    d3 = w.ray_distances(np.array([[0.5, 0.2]]), np.array([math.pi / 2]), 1.0, exclude="other")
    assert d3[0] == pytest.approx(0.3 - R)
    with pytest.raises(UnknownNameError, match="did you mean 'other'"):
        w.ray_distances(o, a, 1.0, exclude="othr")


@given(ox=st.floats(0.05, 0.95), oy=st.floats(0.05, 0.95), a=st.floats(-math.pi, math.pi))
def test_ray_distances_match_ray_marching(ox, oy, a):
    s = empty(static_obstacles={"positions": [[0.3, 0.3], [0.7, 0.6]], "radius": 0.06},
              robot={"start": {"x": 0.5, "y": 0.9, "heading": 0.0}})
    w = KinematicWorld(s)
    d = w.ray_distances(np.array([[ox, oy]]), np.array([a]), 2.0, exclude="robot")[0]
    step = np.arange(0.0, 1.5, 1e-4)
    px, py = ox + step * math.cos(a), oy + step * math.sin(a)
    inside = (px <= 0) | (px >= 1) | (py <= 0) | (py >= 1)
    for cx, cy in ((0.3, 0.3), (0.7, 0.6)):
        inside |= np.hypot(px - cx, py - cy) <= 0.06
    marched = step[np.argmax(inside)]
    assert d == pytest.approx(marched, abs=1.1e-4)


# -- light, goal, time-out, determinism ----------------------------------------------------


def test_light_is_one_in_the_lit_area_and_falls_off_outside():
    s = empty(goal={"x": 0.9, "y": 0.9, "radius": 0.15, "light_height": 0.1})
    w = KinematicWorld(s)
    pts = np.array([[0.9, 0.9], [0.8, 0.85], [0.6, 0.9], [0.4, 0.9], [0.1, 0.9]])
    toward = np.zeros(5)
    li = w.light_intensity(pts, toward)
    assert li[0] == 1.0 and li[1] == 1.0
    assert 1.0 > li[2] > li[3] > li[4] > 0.0
    # facing away is dimmer outside the lit area, the same inside it
    away = w.light_intensity(pts, np.full(5, math.pi))
    assert away[0] == 1.0 and away[1] == 1.0
    assert np.all(away[3:] < li[3:])
    # continuous at the lit area's edge
    edge = w.light_intensity(np.array([[0.9 - 0.15 - 1e-7, 0.9]]), np.array([math.pi]))[0]
    assert edge == pytest.approx(1.0, abs=1e-5)


def test_light_matches_the_model_worked_by_hand():
    # goal (0.9, 0.9), lit radius R = 0.15, lamp h = 0.1 above it: (R^2 + h^2) = 0.0325
    s = empty(goal={"x": 0.9, "y": 0.9, "radius": 0.15, "light_height": 0.1})
    w = KinematicWorld(s)
    # d = 0.8, blended in fully (d - R >= R): falloff 0.0325 / (0.64 + 0.01) = 0.05, times
    # the cardioid (1 + cos phi) / 2: facing the lamp 1, sideways 1/2, away 0
    far = np.array([[0.1, 0.9]] * 3)
    np.testing.assert_allclose(w.light_intensity(far, np.array([0.0, math.pi / 2, math.pi])),
                               [0.05, 0.025, 0.0], rtol=0, atol=1e-12)
    # d = 0.225, half way through the blend: falloff 0.0325 / (0.050625 + 0.01), facing away
    # keeps 1 - 0.5 * (1 - 0) = half of it
    falloff = 0.0325 / 0.060625
    mid = np.array([[0.9 - 0.225, 0.9]] * 2)
    np.testing.assert_allclose(w.light_intensity(mid, np.array([0.0, math.pi])), [falloff, falloff / 2],
                               rtol=0, atol=1e-12)


def test_rays_that_skip_robots_see_walls_and_cylinders_only():
    from bayesarb.interfaces import RobotBlindRays

    s = empty(static_obstacles={"positions": [[0.5, 0.8]], "radius": 0.05},
              moving_obstacles=[{"name": "parked", "motion": "still", "speed": 0.0,
                                 "start": {"x": 0.5, "y": 0.65, "heading": 0.0}}])
    w = KinematicWorld(s)
    assert isinstance(w, RobotBlindRays)
    o, up = np.array([[0.5, 0.5]]), np.array([math.pi / 2])
    assert w.ray_distances(o, up, 1.0, exclude="robot")[0] == pytest.approx(0.15 - R)     # the parked robot
    assert w.static_ray_distances(o, up, 1.0)[0] == pytest.approx(0.75 - 0.5)            # the cylinder behind it
    assert np.isinf(w.static_ray_distances(o, up, 0.2)[0])


def test_goal_and_timeout_are_the_episode_rules_not_the_worlds():
    s = empty(goal={"x": 0.8, "y": 0.5, "radius": 0.05}, time_limit=3.0,
              robot={"start": {"x": 0.5, "y": 0.5, "heading": 0.0}})
    w = KinematicWorld(s)
    rules = EpisodeRules(s)
    verdicts = []
    for tick in range(1, 41):
        obs, ev = w.step(MotorCommand(0.1, 0.1))
        assert ev == [] and not obs.done  # the world reports contacts only
        verdicts.append(rules.judge(tick, obs, ev))
        if verdicts[-1].outcome is not None:
            break
    # the centre enters the goal area after 0.25 m, i.e. 25 steps of 10 mm
    assert len(verdicts) == 25 and verdicts[-1].outcome == "success"
    assert [e.kind for e in verdicts[-1].events] == ["goal"]
    assert verdicts[-1].events[0].detail["distance"] == pytest.approx(0.05, abs=1e-9)
    w.reset(0)
    for tick in range(1, 31):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        verdict = rules.judge(tick, obs, ev)
        assert (verdict.outcome is None) == (tick < 30)
    assert [e.kind for e in verdict.events] == ["timeout"] and obs.time == pytest.approx(3.0)


def test_same_seed_same_run_and_seeds_differ():
    s = arena_scenario(static_obstacles={"count": 4}, moving_obstacles=[{"count": 2, "motion": "wander"}],
                       robot={"start": {"x": [0.1, 0.9], "y": [0.1, 0.9]}})

    def run(seed):
        w = KinematicWorld(s)
        out = [w.reset(seed)]
        rng = np.random.default_rng(7)
        for _ in range(150):
            out.append(w.step(MotorCommand(*rng.uniform(-0.12, 0.12, 2))))
        return repr(out), w.layout

    a, la = run(5)
    b, lb = run(5)
    c, lc = run(6)
    assert a == b and la == lb
    assert a != c and la != lc


def test_unknown_motion_is_reported_with_a_suggestion():
    s = arena_scenario(moving_obstacles=[{"motion": "wandr"}])
    with pytest.raises(UnknownNameError, match="did you mean 'wander'"):
        KinematicWorld(s)


@settings(max_examples=8)
@given(seed=st.integers(0, 10_000))
def test_wanderers_never_leave_the_arena_and_avoid_walls(seed):
    s = arena_scenario(static_obstacles={"count": 4}, moving_obstacles=[{"count": 2, "motion": "wander"}],
                       robot={"start": {"x": [0.1, 0.9], "y": [0.1, 0.9]}})
    w = KinematicWorld(s)
    w.reset(seed)
    static_hits = 0
    for _ in range(600):
        obs, ev = w.step(MotorCommand(0.0, 0.0))
        static_hits += sum(1 for e in ev if e.body != "robot" and not e.other.startswith("robot:"))
        for p in obs.obstacles.values():
            assert R - 1e-9 <= p.x <= 1 - R + 1e-9 and R - 1e-9 <= p.y <= 1 - R + 1e-9
            for c in w.layout.cylinders:
                assert math.hypot(p.x - c.x, p.y - c.y) >= R + c.radius - 1e-9
    # the wanderers sense walls and cylinders: bumps into them are rare
    assert static_hits <= 3
