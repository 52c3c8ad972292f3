"""benchmarks/escape_lookahead.py: its kinematics and gaps against hand-computed
geometry, and the shield it builds acting on a real episode."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import numpy as np  # noqa: E402
from bayesarb_khepera.tracking import RING as _RING  # noqa: E402
from bayesarb_khepera.tracking import min_gap, predict  # noqa: E402
from bayesarb_khepera.tracking import ring_runs as _runs  # noqa: E402
from escape_lookahead import run, static_gap  # noqa: E402


def test_equal_wheels_drive_a_straight_line_and_opposite_wheels_turn_on_the_spot():
    path = predict(0.2, 0.3, math.pi / 2, 0.1, 0.1, 0.053, 5, 0.1)
    assert math.isclose(path[-1][0], 0.2, abs_tol=1e-12) and math.isclose(path[-1][1], 0.35)
    spin = predict(0.2, 0.3, 0.0, -0.05, 0.05, 0.053, 7, 0.1)
    assert all(p == (0.2, 0.3) for p in spin)


@settings(max_examples=60, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(0.01, 0.1), st.floats(-1.0, 1.0))
def test_each_tick_moves_v_dt_along_a_heading_turned_by_w_dt(heading, speed, ratio):
    """Wheels (v_l, v_r): each tick the robot turns by (v_r - v_l) / axle * dt, then moves
    (v_l + v_r) / 2 * dt along the new heading."""
    axle, dt, left, right = 0.053, 0.1, speed, speed * ratio
    v, w = 0.5 * (left + right), (right - left) / axle
    path = [(0.5, 0.5)] + predict(0.5, 0.5, heading, left, right, axle, 8, dt)
    for k in range(1, len(path)):
        dx, dy = path[k][0] - path[k - 1][0], path[k][1] - path[k - 1][1]
        assert math.isclose(math.hypot(dx, dy), abs(v) * dt, rel_tol=1e-9, abs_tol=1e-15)
        if abs(v) > 1e-9:
            h = heading + w * dt * k
            assert math.isclose(dx, v * dt * math.cos(h), abs_tol=1e-12)
            assert math.isclose(dy, v * dt * math.sin(h), abs_tol=1e-12)


def test_the_gap_to_a_body_on_a_collision_course_is_the_hand_computed_one():
    """Robot still at the origin; a body 0.2 m east coming west at 0.05 m/s: after k
    ticks of 0.1 s it is 0.2 - 0.005 k away, so over 10 ticks the least gap is 0.15 minus
    the contact distance; one moving north at 0.05 m/s from (0.2, -0.05) passes closest
    (0.2 m) at tick 10."""
    still = [(0.0, 0.0)] * 10
    assert math.isclose(min_gap(still, [(0.2, 0.0, -0.05, 0.0)], 0.1, 0.07), 0.15 - 0.07)
    assert math.isclose(min_gap(still, [(0.2, -0.05, 0.0, 0.05)], 0.1, 0.07), 0.2 - 0.07)
    assert min_gap(still, [], 0.1, 0.07) == math.inf


def test_the_static_gap_is_the_nearest_wall_or_cylinder_surface():
    path = [(0.5, 0.5), (0.5, 0.9)]
    assert math.isclose(static_gap(path, [], 1.0, 1.0, 0.035), 0.1 - 0.035)
    assert math.isclose(static_gap(path, [(0.6, 0.5, 0.03)], 1.0, 1.0, 0.035), 0.1 - 0.03 - 0.035)


def test_the_truth_shield_acts_and_leaves_no_collision_with_a_moving_robot_in_head_on_slow():
    """head_on_slow.yaml: one robot coming straight at the robot's line. The shield that
    knows the true poses acts in every trial; without it the baseline meets the robot."""
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    s = load_scenario(ROOT / "scenarios" / "head_on_slow.yaml")
    seeds = trial_seeds(int(s.seed), 3)
    bare = run(s, "baseline", "none", "all", 1.0, 0.01, 0.0, seeds)
    shielded = run(s, "baseline", "truth", "all", 1.0, 0.01, 0.0, seeds)
    assert bare["collision"] == 3 and bare["fired"] == 0
    assert shielded["fired"] > 0
    assert shielded["collision"] < bare["collision"]


@given(st.lists(st.booleans(), min_size=8, max_size=8))
def test_runs_split_the_seen_sensors_into_neighbours_around_the_ring(mask):
    """Every seen sensor is in exactly one run, each run is consecutive around the ring
    (sensor order 0 1 2 3 4 5 7 6, then back to 0), and the sensors either side of a run
    see nothing."""
    seen = np.array(mask)
    runs = _runs(seen)
    flat = [int(i) for r in runs for i in r]
    assert sorted(flat) == [i for i in range(8) if mask[i]]
    pos = {sensor: k for k, sensor in enumerate(_RING)}
    for r in runs:
        ks = [pos[int(i)] for i in r]
        assert all((b - a) % 8 == 1 for a, b in zip(ks, ks[1:]))
        if len(r) < 8:
            assert not seen[_RING[(ks[0] - 1) % 8]] and not seen[_RING[(ks[-1] + 1) % 8]]


def test_the_estimate_error_sees_the_crossing_robot_move_at_about_its_speed():
    """crossing.yaml's robot crosses at 0.05 m/s: on the ticks it is in IR range the
    motion perception's speed for it is of that order, its centre within centimetres."""
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    from escape_lookahead import estimate_error

    s = load_scenario(ROOT / "scenarios" / "crossing.yaml")
    e = estimate_error(s, "motion-noevade", trial_seeds(int(s.seed), 4))
    assert e["ticks"] > 10
    assert 0.02 < e["speed"] < 0.1
    assert e["position"][0] < 0.03
    assert 0.0 < e["velocity"][0] <= e["velocity"][1]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 120 * 26 - 1))
def test_the_fit_grid_readings_are_the_rays_first_hits_found_by_marching(k):
    """Each candidate disc's eight expected readings are, per sensor, the larger IR
    response of its two rays (from the rim, ±7.5° off the axis): the first hit found by
    stepping along each ray in 0.05 mm steps agrees with the closed form to within the IR
    curve's slope over one step; and the fit recovers the candidate from those readings."""
    from bayesarb_khepera.sensors import IR_RANGE, ir_response

    from bayesarb_khepera.sensors import SENSOR_AXES as _SENSOR_ANGLES
    from bayesarb_khepera.tracking import fit_grid as _fit_grid
    from escape_lookahead import _fitted_centre

    body, radius = 0.035, 0.035
    cx, cy, expected = _fit_grid(body, radius)
    steps = np.arange(0.0, IR_RANGE + 1e-9, 0.00005)
    marched = np.zeros(8)
    for sensor in range(8):
        axis = _SENSOR_ANGLES[sensor]
        ox, oy = body * math.cos(axis), body * math.sin(axis)
        for off in (-7.5, 7.5):
            a = axis + math.radians(off)
            px, py = ox + steps * math.cos(a), oy + steps * math.sin(a)
            inside = np.flatnonzero(np.hypot(px - cx[k], py - cy[k]) <= radius)
            if inside.size:
                marched[sensor] = max(marched[sensor], float(ir_response(steps[inside[0]])))
    assert np.allclose(marched, expected[k], atol=3.0)  # the curve falls at most 40 units per mm
    runs = _runs(expected[k] > 100)
    if len(runs) == 1:
        (run_,) = runs
        fx, fy = _fitted_centre(expected[k], run_, body, radius)
        assert math.hypot(fx - cx[k], fy - cy[k]) < 1e-9 or \
            np.allclose(expected[int(np.argmin(np.hypot(cx - fx, cy - fy)))][run_], expected[k][run_])


def test_the_ir_escape_never_drives_into_what_the_sensors_see_near():
    """A robot closing in from behind at 0.05 m/s: with nothing near ahead, the escape
    drives ahead; with the front sensors reading near, no candidate moving ahead is taken
    (a spin, a stop or nothing instead); with the rear near as well, only a spin or a stop."""
    from bayesarb.arms import build_arm
    from bayesarb.interfaces import MotorCommand
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario

    from escape_lookahead import Shield

    s = load_scenario(ROOT / "scenarios" / "paper.yaml")
    episode = build_arm(s, "motion-noevade", get_host()).start(int(s.seed), detail=False)
    shield = Shield(episode, "ir-fit", "all", 1.0, 0.01, 0.0)
    behind = [(0.5 - 0.09, 0.5, 0.05, 0.0)]  # 9 cm behind a robot at (0.5, 0.5) facing +x
    still = MotorCommand(0.0, 0.0)
    clear = np.zeros(8)
    chosen = shield._escape(still, 0.5, 0.5, 0.0, clear, behind)
    assert chosen is not None and chosen[0] + chosen[1] > 0
    front = clear.copy()
    front[[2, 3]] = 600.0
    chosen = shield._escape(still, 0.5, 0.5, 0.0, front, behind)
    assert chosen is None or chosen[0] + chosen[1] <= 0
    both = front.copy()
    both[[6, 7]] = 600.0
    chosen = shield._escape(still, 0.5, 0.5, 0.0, both, behind)
    assert chosen is None or chosen[0] + chosen[1] == 0


@settings(max_examples=40, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.0, 0.12), st.floats(-0.1, 0.1), st.floats(0.01, 0.06))
def test_the_vectorised_ray_cast_is_the_worlds(angle, reach, offset, radius):
    """ir-pf's and ir-fit's ray-disc distances (one numpy call) against the world's own
    ray cast, one ray at a time."""
    from bayesarb_kinematic.geometry import _ray_disc
    from bayesarb_khepera.tracking import ray_discs as _ray_discs

    px, py = 0.3, 0.4
    c, s = math.cos(angle), math.sin(angle)
    cx = px + reach * c - offset * s
    cy = py + reach * s + offset * c
    got = float(_ray_discs(np.array(px), np.array(py), np.array(c), np.array(s), np.array(cx), np.array(cy),
                           radius))
    want = _ray_disc(px, py, c, s, cx, cy, radius)
    assert got == want or math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-15)


def _ir(robot: tuple[float, float, float], disc: tuple[float, float], rng: np.random.Generator,
        body: float = 0.035, radius: float = 0.035) -> np.ndarray:
    """The eight IR readings a robot at ``robot`` gets from one disc, ray by ray with the
    world's ray cast (two rays per sensor at ±7.5°, the nearer hit) and the sensors'
    uniform noise of ±5 % of full scale."""
    from bayesarb_kinematic.geometry import _ray_disc
    from bayesarb_khepera.sensors import SENSOR_AXES, ir_response

    x, y, h = robot
    out = np.zeros(8)
    for i, a in enumerate(SENSOR_AXES):
        px, py = x + body * math.cos(h + a), y + body * math.sin(h + a)
        d = min(_ray_disc(px, py, math.cos(h + a + e), math.sin(h + a + e), disc[0], disc[1], radius)
                for e in (math.radians(-7.5), math.radians(7.5)))
        out[i] = float(ir_response(d))
    return np.clip(out + rng.uniform(-1.0, 1.0, 8) * 0.05 * 1023.0, 0.0, 1023.0)


def _tracker(seed: int = 3):
    from bayesarb_khepera.tracking import ParticleTracker

    walls = np.array([(0.0, 0.0, 1.0, 0.0), (1.0, 0.0, 1.0, 1.0), (1.0, 1.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.0)])
    return ParticleTracker(0.035, 0.035, 100.0, 0.1, 1.0, 1.0, walls, np.random.default_rng(seed))


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_the_particle_filter_follows_a_body_crossing_ahead(seed):
    """A disc crossing 20 mm ahead of the standing robot at 0.04 m/s, seen by the front
    sensors one after another (a track starts once two of them see it, about 13 ticks
    in): from the track's sixth tick on, it is within 6 mm
    of it and its velocity within 0.015 m/s of the truth (the wanderers' speed is 0.05)."""
    rng = np.random.default_rng(seed + 10)
    tracker = _tracker(seed)
    robot, velocity = (0.5, 0.5, 0.0), (0.0, -0.04)
    errors = []
    for k in range(24):
        disc = (0.59, 0.57 + velocity[1] * 0.1 * k)
        tracks = tracker.update(_ir(robot, disc, rng), np.array(robot))
        near = min(tracks, key=lambda t: math.dist(t.mean[:2], disc), default=None)  # none before it is seen
        if near is not None and near.age >= 6:
            mx, my, ex, ey = near.mean
            errors.append((math.dist((mx, my), disc), math.hypot(ex - velocity[0], ey - velocity[1])))
    assert len(errors) >= 3, errors
    assert max(e[0] for e in errors) < 0.006, errors
    assert max(e[1] for e in errors) < 0.015, errors


@pytest.mark.parametrize("where", [(0.58, 0.52), (0.5, 0.59)])
def test_the_particle_filter_reads_a_standing_body_as_standing(where):
    """A cylinder ahead or at the left flank: its track's speed stays far below the
    perception's moving step (2 mm per tick, 0.02 m/s), so the shield never acts on it."""
    rng = np.random.default_rng(7)
    tracker = _tracker(7)
    robot = (0.5, 0.5, 0.0)
    for _ in range(12):
        tracks = tracker.update(_ir(robot, where, rng), np.array(robot))
    near = min(tracks, key=lambda t: math.dist(t.mean[:2], where))
    assert math.dist(near.mean[:2], where) < 0.012, near.mean
    assert math.hypot(*near.mean[2:]) < 0.005, near.mean


def test_a_track_out_of_sight_is_kept_for_the_forget_ticks_then_dropped():
    """A body seen, then gone from every sensor: its track is kept (carried on by the
    motion model, where no ray reaches it) for PF_FORGET ticks without support, then
    dropped."""
    from bayesarb_khepera.tracking import PF_FORGET

    rng = np.random.default_rng(2)
    tracker = _tracker(2)
    robot = (0.5, 0.5, 0.0)
    for _ in range(8):
        tracker.update(_ir(robot, (0.58, 0.52), rng), np.array(robot))
    far = (0.9, 0.9)  # out of every sensor's range: the readings are noise alone
    for k in range(1, PF_FORGET + 1):
        tracks = tracker.update(_ir(robot, far, rng), np.array(robot))
        assert len(tracks) == 1 and tracks[0].unsupported == k, (k, [t.unsupported for t in tracks])
    assert tracker.update(_ir(robot, far, rng), np.array(robot)) == []
