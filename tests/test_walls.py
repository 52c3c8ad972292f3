"""Inner walls: cone IR sensing against hand geometry in both worlds, the perception's
guard sensors and light_blocked, the wall_follow behavior, driving past a wall's end
with the paper's models, the walls family's path check, and the walls arm end to end."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.control import run_episode
from bayesarb.interfaces import ConeSensing
from bayesarb.scenario import scenario_from_dict
from bayesarb.testing.world import arena_scenario
from bayesarb_khepera import IRSensor, KheperaPerception, WallFollow
from bayesarb_khepera.sensors import IR_RANGE
from bayesarb_kinematic import KinematicWorld
from bayesarb_kinematic.geometry import cone_distance

ROOT = Path(__file__).resolve().parents[1]
R = 0.035
WALL = ((0.5, 0.2), (0.5, 0.6))  # a stub: its end at (0.5, 0.6) is free


def _family():
    spec = importlib.util.spec_from_file_location("walls_family", ROOT / "scenarios/walls/family.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


# -- the geometry of a cone --------------------------------------------------------------


def _brute(axis, half, segs, discs, n=4001):
    """The nearest sampled point inside the cone (segments densely, discs on their rim and
    along the radius toward the apex)."""
    pts = []
    for ax, ay, bx, by in segs:
        t = np.linspace(0.0, 1.0, n)
        pts.append(np.stack([ax + t * (bx - ax), ay + t * (by - ay)], 1))
    for cx, cy, r in discs:  # the filled disc: rings from the centre to the rim
        th = np.linspace(-math.pi, math.pi, n)
        for rho in np.linspace(0.0, r, 101):
            pts.append(np.stack([cx + rho * np.cos(th), cy + rho * np.sin(th)], 1))
    p = np.concatenate(pts)
    dev = np.abs((np.arctan2(p[:, 1], p[:, 0]) - axis + math.pi) % (2 * math.pi) - math.pi)
    inside = p[dev <= half]
    return float(np.hypot(inside[:, 0], inside[:, 1]).min()) if len(inside) else math.inf


coord = st.floats(-1.0, 1.0)


@settings(max_examples=60, deadline=None)
@given(seg=st.tuples(coord, coord, coord, coord), axis=st.floats(-math.pi, math.pi), half=st.floats(0.05, 1.5))
def test_cone_distance_to_a_segment_is_the_nearest_point_in_the_cone(seg, axis, half):
    exact = cone_distance(0.0, 0.0, axis, half, [seg], [])
    sampled = _brute(axis, half, [seg], [])
    length = math.hypot(seg[2] - seg[0], seg[3] - seg[1])
    if math.isinf(sampled):  # the sampling may miss a sliver at the cone's edge
        assert math.isinf(exact) or exact >= 0.0
        return
    assert exact <= sampled + 1e-9  # never further than a point in the cone
    assert exact >= sampled - length / 4000 - 1e-9  # and no nearer than the sampling allows


@settings(max_examples=60, deadline=None)
@given(cx=coord, cy=coord, r=st.floats(0.01, 0.3), axis=st.floats(-math.pi, math.pi), half=st.floats(0.05, 1.5))
def test_cone_distance_to_a_disc_is_the_nearest_point_in_the_cone(cx, cy, r, axis, half):
    if math.hypot(cx, cy) <= r:
        assert cone_distance(0.0, 0.0, axis, half, [], [(cx, cy, r)]) == 0.0
        return
    exact = cone_distance(0.0, 0.0, axis, half, [], [(cx, cy, r)])
    sampled = _brute(axis, half, [], [(cx, cy, r)], n=2001)
    if not math.isinf(sampled):
        assert exact <= sampled + 1e-9  # never further than a point of the disc in the cone
    # and no nearer than where the cone's rays enter the disc (each ray's entry by the
    # quadratic, 20001 rays edge to edge: the sampled points above are too sparse when
    # the apex nearly touches the rim)
    phi = np.linspace(axis - half, axis + half, 20001)
    along = cx * np.cos(phi) + cy * np.sin(phi)
    disc = along ** 2 - (cx * cx + cy * cy - r * r)
    hit = (disc >= 0) & (along > 0)
    if not hit.any():
        assert math.isinf(exact) or exact >= math.hypot(cx, cy) - r - 1e-9
        return
    entry = float((along[hit] - np.sqrt(disc[hit])).min())
    assert exact <= entry + 1e-9
    assert exact >= entry - 1e-6 * math.hypot(cx, cy)


# -- the sensor against a wall at every angle of approach, in both worlds ----------------


def _stub_scenario():
    return arena_scenario(arena={"width": 1.0, "height": 1.0, "walls": [list(map(list, WALL))]},
                          static_obstacles={"positions": []}, moving_obstacles=[],
                          robot={"start": {"x": 0.2, "y": 0.2, "heading": 0.0}},
                          goal={"x": 0.9, "y": 0.9, "radius": 0.05})


def _segment_gap(x, y, a, b):
    ax, ay = a
    ex, ey = b[0] - ax, b[1] - ay
    t = min(max(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
    return math.hypot(x - ax - t * ex, y - ay - t * ey), (ax + t * ex, ay + t * ey)


def _box_gap(x, y, half_thickness):
    """Distance from (x, y) to the pybullet wall box on WALL (thickness 2 * half)."""
    dx = max(abs(x - WALL[0][0]) - half_thickness, 0.0)
    dy = max(abs(y - 0.4) - 0.2, 0.0)
    return math.hypot(dx, dy)


approach = dict(s=st.floats(0.6, 1.25), side=st.sampled_from([-1.0, 1.0]), gap=st.floats(0.002, 0.045),
                bearing=st.floats(-math.radians(112.0), math.radians(112.0)), turn=st.floats(-math.pi, math.pi))


def _pose_near_the_stub(s, side, gap, turn, bearing):
    """A robot centre ``gap`` from the stub's rim: beside it (s <= 1) or off its end (s > 1,
    at angle ``turn`` round the end); heading so that the nearest wall point lies at ``bearing``."""
    (ax, ay), (bx, by) = WALL
    if s <= 1.0:
        px, py = ax, ay + s * (by - ay)
        x, y = px + side * (R + gap), py
    else:
        a = math.radians(90.0) + side * min((s - 1.0) * 4.0, 1.0) * turn / 2.0  # round the free end
        x, y = bx + (R + gap) * math.cos(a), by + (R + gap) * math.sin(a)
    _, (nx, ny) = _segment_gap(x, y, (ax, ay), (bx, by))
    heading = math.atan2(ny - y, nx - x) - bearing
    return x, y, heading


@settings(max_examples=80, deadline=None)
@given(**approach)
def test_cone_ir_reads_the_true_gap_to_a_wall_side_or_end_kinematic(s, side, gap, bearing, turn):
    w = KinematicWorld(_stub_scenario())
    assert isinstance(w, ConeSensing)
    x, y, heading = _pose_near_the_stub(s, side, gap, turn, bearing)
    w.set_robot_pose(x, y, heading)
    true_gap = _segment_gap(x, y, *WALL)[0] - R
    ir = IRSensor(noise=0.0, cone=True, aperture_deg=22.5)
    # the nearest wall point lies in the front sectors: some sensor reads exactly that gap
    assert float(ir.distances(w).min()) == pytest.approx(true_gap, abs=1e-9)
    # the paper's two rays per sensor can miss it entirely (ends, shallow angles): the cone
    # never reads further than the rays
    rays = IRSensor(noise=0.0).distances(w)
    assert float(ir.distances(w).min()) <= float(rays.min()) + 1e-12


@pytest.fixture(scope="module")
def bullet_stub():
    pytest.importorskip("pybullet")
    from bayesarb_pybullet.world import PybulletWorld

    with PybulletWorld(_stub_scenario()) as w:
        yield w


#: the pybullet wall is a box: its nearest point lies up to about 1.5° off the segment's
#: (which ``bearing`` places; measured over a grid of these approaches), so the bearings
#: stay well inside the sectors' ±112.5° (at 111.9° a box point fell outside)
bullet_approach = {**approach, "bearing": st.floats(-math.radians(100.0), math.radians(100.0))}


@settings(max_examples=40, deadline=None)
@given(**bullet_approach)
def test_cone_ir_reads_the_true_gap_to_a_wall_side_or_end_pybullet(bullet_stub, s, side, gap, bearing, turn):
    from bayesarb_pybullet.world import INNER_WALL_THICKNESS

    half = INNER_WALL_THICKNESS / 2
    x, y, heading = _pose_near_the_stub(s, side, gap + half, turn, bearing)
    true_gap = _box_gap(x, y, half) - R
    bullet_stub.set_robot_pose(x, y, heading)
    d = IRSensor(noise=0.0, cone=True, aperture_deg=22.5).distances(bullet_stub)
    # the box's nearest point is within a few degrees of the segment's: still in the sectors
    assert float(d.min()) == pytest.approx(true_gap, abs=1e-9)


def test_rays_miss_a_wall_end_that_the_cone_sees():
    """The case that let the paper's sensing hit walls: the stub's end 62° off the heading,
    1 cm from the rim, falls between the 45° and 90° sensors' rays."""
    w = KinematicWorld(_stub_scenario())
    bearing, gap = math.radians(62.0), 0.01
    x, y = WALL[1][0] - (R + gap) * math.cos(math.radians(80)), WALL[1][1] + (R + gap) * math.sin(math.radians(80))
    w.set_robot_pose(x, y, math.atan2(WALL[1][1] - y, WALL[1][0] - x) - bearing)
    assert math.isinf(float(IRSensor(noise=0.0).distances(w).min()))
    assert float(IRSensor(noise=0.0, cone=True, aperture_deg=22.5).distances(w).min()) == pytest.approx(gap, abs=1e-9)
    assert IR_RANGE > gap


# -- the perception ----------------------------------------------------------------------


def _light_toward(bearing_deg):
    """Light readings brightest at the sensor facing ``bearing_deg``."""
    from bayesarb_khepera.sensors import SENSOR_ANGLES_DEG

    return np.array([500.0 + 400.0 * max(0.0, math.cos(math.radians(a - bearing_deg))) for a in SENSOR_ANGLES_DEG])


def test_defaults_keep_the_paper_propositions():
    ir = np.array([0, 0, 0, 0, 0, 950.0, 0, 0])
    old = KheperaPerception(near_sensors=[1, 2, 3, 4]).perceive({"ir": ir, "light": _light_toward(0)}, None)
    assert "nothing" in old.propositions and not {"light_blocked", "light_free"} & old.propositions


def test_guard_sensors_count_only_when_very_close():
    p = KheperaPerception(near_sensors=[1, 2, 3, 4], guard_sensors=[0, 5], guard_threshold=900)
    light = _light_toward(0)
    assert "nothing" in p.perceive({"ir": np.array([0, 0, 0, 0, 0, 850.0, 0, 0]), "light": light}, None).propositions
    assert "near_obstacle" in p.perceive({"ir": np.array([0, 0, 0, 0, 0, 950.0, 0, 0]), "light": light},
                                         None).propositions


def test_light_blocked_needs_an_obstacle_toward_the_light_for_blocked_ticks():
    p = KheperaPerception(light_blocked=True, blocked_ticks=3)
    wall_ahead = {"ir": np.array([0, 0, 300.0, 300.0, 0, 0, 0, 0]), "light": _light_toward(0)}
    wall_behind = {"ir": np.array([0, 0, 0, 0, 0, 0, 300.0, 300.0]), "light": _light_toward(0)}
    seen = [sorted(p.perceive(wall_ahead, "go_straight").propositions & {"light_blocked", "light_free"})
            for _ in range(4)]
    assert seen == [["light_free"], ["light_free"], ["light_blocked"], ["light_blocked"]]
    p.reset()
    assert "light_free" in p.perceive(wall_behind, "go_straight").propositions


def test_light_blocked_holds_while_following_until_brighter_than_where_the_wall_was_met():
    p = KheperaPerception(light_blocked=True, blocked_ticks=1, leave_margin=10)
    free_ir = np.zeros(8)
    met = _light_toward(0)
    p.perceive({"ir": np.array([0, 0, 300.0, 300.0, 0, 0, 0, 0]), "light": met}, "go_straight")
    p.perceive({"ir": np.array([300.0, 0, 0, 0, 0, 0, 0, 0]), "light": met}, "wall_follow")  # met here
    assert "light_blocked" in p.perceive({"ir": free_ir, "light": met + 5.0}, "wall_follow").propositions
    assert "light_free" in p.perceive({"ir": free_ir, "light": met + 11.0}, "wall_follow").propositions


# -- the wall_follow behavior --------------------------------------------------------------


def _readings(ir, bearing=0.0):
    return {"ir": np.array(ir, dtype=float), "light": _light_toward(bearing)}


def test_wall_follow_keeps_the_wall_on_the_nearer_side_and_turns_away_from_what_is_ahead():
    b = WallFollow()
    b.on_selected()
    c = b.command(_readings([0, 0, 0, 400, 500, 300, 0, 0]), 0.1)  # the wall ahead-right
    assert c.left < c.right  # rotates left, away from it: the wall is kept on the right
    c = b.command(_readings([0, 0, 0, 0, 0, 300, 0, 0]), 0.1)  # the wall right, at the target
    assert c.left == pytest.approx(c.right) and c.left > 0
    c = b.command(_readings([0, 0, 0, 0, 0, 100, 0, 0]), 0.1)  # too far: steer toward it
    assert c.left > c.right > 0
    c = b.command(_readings([0, 0, 0, 0, 0, 0, 0, 0]), 0.1)  # lost (a wall end): arc round it
    assert c.left > c.right > 0 and c.right == pytest.approx(0.25 * c.left)


def test_wall_follow_side_from_the_light_when_the_wall_is_dead_ahead():
    b = WallFollow()
    b.on_selected()
    c = b.command(_readings([0, 0, 400, 400, 0, 0, 0, 0], bearing=40.0), 0.1)
    assert c.left < c.right  # light to the left: turn left, the wall on the right
    b.on_selected()
    c = b.command(_readings([0, 0, 400, 400, 0, 0, 0, 0], bearing=-40.0), 0.1)
    assert c.left > c.right


# -- driving past a wall's end with the paper's models -------------------------------------


def _past_the_end(angle_deg, offset, arm):
    """The robot 0.3 m from the stub's free end, heading past it at ``angle_deg`` to the
    wall with its centre line ``offset`` beside the end; the light beyond."""
    (bx, by) = WALL[1]
    a = math.radians(angle_deg)
    heading = -math.pi / 2 + a  # along the wall, downward, tilted by angle
    nx, ny = -math.sin(heading), math.cos(heading)
    tx, ty = bx + offset * nx, by + offset * ny
    x, y = tx - 0.3 * math.cos(heading), ty - 0.3 * math.sin(heading)
    x, y = min(max(x, 0.05), 0.95), min(max(y, 0.05), 0.95)
    if _segment_gap(x, y, *WALL)[0] < R + 0.01:
        return None
    doc = {
        "name": "past-the-end", "world": "kinematic", "seed": 3,
        "arena": {"width": 1.0, "height": 1.0, "walls": [list(map(list, WALL))]},
        "static_obstacles": {"positions": []},
        "goal": {"x": 0.5 + 0.35 * math.copysign(1.0, -nx if abs(nx) > 1e-9 else 1.0), "y": 0.1, "radius": 0.08},
        "robot": {"start": {"x": x, "y": y, "heading": heading}, "max_speed": 0.1},
        "noise": 0.05, "time_limit": 20, "control_step": 0.1,
        "sensors": {"ir": {"params": {"cone": True, "aperture_deg": 22.5}}},
        "controller": {"behavior_network": "bayesarb:paper_bn", "bayesian_network": "bayesarb:paper_bayes",
                       "perception_params": {"near_threshold": 120, "near_sensors": [1, 2, 3, 4],
                                             "guard_sensors": [0, 5], "guard_threshold": 900,
                                             "near_light_level": 100, "shade_level": 1024}},
    }
    try:
        scenario = scenario_from_dict(doc)
    except Exception:  # noqa: BLE001 - a start the pen cannot hold is not a case
        return None
    return run_episode(scenario, arm=arm)


@settings(max_examples=12, deadline=None)
@given(angle=st.floats(-80.0, 80.0), offset=st.floats(-0.06, 0.06), arm=st.sampled_from(["proposed", "baseline"]))
def test_driving_past_a_wall_end_at_any_angle_never_touches_it(angle, offset, arm):
    result = _past_the_end(angle, offset, arm)
    if result is None:
        return
    assert result.summary["outcome"] != "collision", (angle, offset, arm, result.summary["collided_with"])


# -- the family and the arm ----------------------------------------------------------------


def test_path_check_against_hand_cases():
    family = _family()
    across = [[[0.6, 0.0], [0.6, 1.2]]]
    assert not family.reachable(across, [], (0.2, 0.2), R)  # a wall right across the pen
    door = [[[0.6, 0.0], [0.6, 0.5]], [[0.6, 0.62], [0.6, 1.2]]]  # a 12 cm door: 7 cm body + 2 x 2 cm
    assert family.reachable(door, [], (0.2, 0.2), R)
    assert not family.reachable(door, [(0.6, 0.56, 0.03)], (0.2, 0.2), R)  # a cylinder in the door
    narrow = [[[0.6, 0.0], [0.6, 0.5]], [[0.6, 0.6], [0.6, 1.2]]]  # 10 cm: too tight with the margin
    assert not family.reachable(narrow, [], (0.2, 0.2), R)


def test_generated_pens_validate_and_have_a_path(tmp_path):
    family = _family()
    paths = family.generate(77, 1, "t", tmp_path)
    for path in paths:
        out = subprocess.run([sys.executable, "-m", "bayesarb", "validate", str(path)], capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr


def test_the_walls_arm_runs_end_to_end(tmp_path):
    out = subprocess.run([sys.executable, "-m", "bayesarb", "compare", str(ROOT / "scenarios/walls/report_0.yaml"),
                          "--arms", "proposed,walls", "--reference", "proposed", "--trials", "2", "--no-progress",
                          "--set", "time_limit=5", "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "walls" in out.stdout
    rows = (tmp_path / "r" / "trials.jsonl").read_text().splitlines()
    assert len(rows) == 4


def test_wall_follow_drives_through_a_narrow_passage_and_rotates_when_nearly_touching():
    b = WallFollow()
    b.on_selected()
    b.command(_readings([0, 0, 0, 0, 300, 400, 0, 0]), 0.1)  # the wall on the right
    c = b.command(_readings([700, 300, 0, 0, 300, 300, 0, 0]), 0.1)  # close on both sides, the left nearer
    assert c.left > 0 and c.right > 0  # drives on at half speed, never swings between the sides
    assert (c.left + c.right) / 2 == pytest.approx(0.05)
    assert c.left > c.right  # steering right, toward the side that reads farther
    c = b.command(_readings([0, 0, 0, 0, 900, 300, 0, 0]), 0.1)  # nearly touching on the right
    assert c.left == pytest.approx(-c.right) and c.left < 0  # rotates in place, to the left
