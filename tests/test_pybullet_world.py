"""The pybullet world against hand geometry: rays, collisions, events, determinism, steps.

Scenarios are written as YAML into a temporary folder; moving obstacles use throwaway
motions registered for these tests only (``pbtest-*``), so the tests do not depend on
the robot kit.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import bayesarb
from bayesarb.episode import EpisodeRules
from bayesarb.errors import ScenarioError, UnknownNameError
from bayesarb.interfaces import MotorCommand, Motion, Pose
from bayesarb.plugins import get_host
from bayesarb.scenario import load_scenario, sample_layout

pytest.importorskip("pybullet")

from bayesarb_pybullet.world import INNER_WALL_THICKNESS, PybulletWorld  # noqa: E402

R = 0.035            # the default robot radius
TOL = 1e-6           # m: the deepest a body may end inside another
TOUCH = 5e-5         # m: how far short of a cylinder the solver may stop a disc (GJK tolerance)
TOP = 0.12           # the default robot.max_speed


# -- throwaway motions ------------------------------------------------------------------


class _Straight(Motion):
    """Drives straight at ``speed``; remembers what it was told it hit."""

    name = "pbtest-straight"

    def __init__(self, speed: float = 0.08, turn: float = 0.0) -> None:
        self.speed = speed
        self.turn = turn
        self.hits: list[str] = []

    def command(self, pose: Pose, world: Any, time: float) -> MotorCommand:
        return MotorCommand(self.speed - self.turn, self.speed + self.turn)

    def notify_collision(self, other: str) -> None:
        self.hits.append(other)


class _Bounce(Motion):
    """Senses walls and cylinders (not robots) and turns a random way when close."""

    name = "pbtest-bounce"

    def __init__(self, speed: float = 0.08) -> None:
        self.speed = speed
        self.rng = np.random.default_rng(0)
        self.name_ = ""

    def bind(self, name: str, **_: Any) -> None:
        self.name_ = name

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def command(self, pose: Pose, world: Any, time: float) -> MotorCommand:
        angles = pose.heading + np.array([-0.6, 0.0, 0.6])
        d = world.ray_distances(np.array([[pose.x, pose.y]] * 3), angles, 0.15, exclude=self.name_,
                                include_robots=False)
        if np.isfinite(d).any():
            s = self.speed * (1 if self.rng.random() < 0.5 else -1)
            return MotorCommand(-s, s)
        return MotorCommand(self.speed, self.speed)


class _Motions:
    @bayesarb.hookimpl
    def bayesarb_register_motions(self, register: Any) -> None:
        register("pbtest-straight", _Straight)
        register("pbtest-bounce", _Bounce)


@pytest.fixture(scope="module", autouse=True)
def _motions() -> Any:
    host = get_host()
    host.register_plugin(_Motions(), "pbtest-motions")
    yield
    host.unregister_plugin("pbtest-motions")


def write_scenario(folder: Path, **doc: Any) -> Any:
    """Write a scenario YAML (plus the behavior-network file it must name) and load it."""
    (folder / "bn.yaml").write_text("name: placeholder\n")
    base: dict[str, Any] = {
        "name": "pybullet-test",
        "world": "pybullet",
        # a corner no robot centre can reach: no goal events unless a test asks for them
        "goal": {"x": 0.0, "y": 0.0, "radius": 0.01},
        "robot": {"start": {"x": 0.5, "y": 0.5, "heading": 0.0}},
        "time_limit": 600,
        "controller": {"behavior_network": "bn.yaml"},
    }
    base.update(doc)
    path = folder / f"{base['name']}.yaml"
    path.write_text(yaml.safe_dump(base))
    return load_scenario(path)


CYLINDERS = [(0.25, 0.25), (0.75, 0.3), (0.5, 0.75)]
CYL_R = 0.05


@pytest.fixture(scope="module")
def pen(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """A 1 m pen with three fixed cylinders, no moving obstacles; one world for the module."""
    s = write_scenario(tmp_path_factory.mktemp("pen"), name="pen",
                       static_obstacles={"radius": CYL_R, "positions": [list(c) for c in CYLINDERS]})
    world = PybulletWorld(s)
    yield world
    world.close()


def clearances(x: float, y: float) -> dict[str, float]:
    """Hand geometry: free distance between the robot's disc and every static body."""
    out = {"wall:west": x - R, "wall:east": 1.0 - x - R, "wall:south": y - R, "wall:north": 1.0 - y - R}
    for i, (cx, cy) in enumerate(CYLINDERS):
        out[f"cylinder{i}"] = math.hypot(x - cx, y - cy) - R - CYL_R
    return out


def ray_truth(ox: float, oy: float, angle: float) -> float:
    """Hand geometry: distance from an origin inside the pen to the pen's walls and the cylinders."""
    dx, dy = math.cos(angle), math.sin(angle)
    best = math.inf
    for t in ((1.0 - ox) / dx if dx > 0 else math.inf, -ox / dx if dx < 0 else math.inf,
              (1.0 - oy) / dy if dy > 0 else math.inf, -oy / dy if dy < 0 else math.inf):
        best = min(best, t)
    for cx, cy in CYLINDERS:
        qx, qy = ox - cx, oy - cy
        b = qx * dx + qy * dy
        c = qx * qx + qy * qy - CYL_R ** 2
        disc = b * b - c
        if disc >= 0 and -b - math.sqrt(disc) >= 0:
            best = min(best, -b - math.sqrt(disc))
    return best


# -- rays -----------------------------------------------------------------------------


def test_rays_to_the_walls_in_the_four_directions(pen: PybulletWorld) -> None:
    pen.reset(0)
    pen.set_robot_pose(0.5, 0.5, 0.0)
    o = np.array([[0.5, 0.5]] * 4)
    a = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])
    d = pen.ray_distances(o, a, 1.0)
    # east and west walls are 0.5 away; north is blocked by cylinder2 (0.75 - 0.05), south is free
    np.testing.assert_allclose(d, [0.5, 0.2, 0.5, 0.5], atol=1e-9)
    assert np.isinf(pen.ray_distances(o, a, 0.3)[[0, 2, 3]]).all()


@settings(max_examples=60)
@given(st.floats(0.01, 0.99), st.floats(0.01, 0.99), st.floats(-math.pi, math.pi))
def test_rays_match_hand_geometry(pen: PybulletWorld, ox: float, oy: float, angle: float) -> None:
    if min(math.hypot(ox - cx, oy - cy) for cx, cy in CYLINDERS) <= CYL_R:
        expected = 0.0  # an origin inside a cylinder sees it at distance 0
    else:
        expected = ray_truth(ox, oy, angle)
    got = pen.ray_distances(np.array([[ox, oy]]), np.array([angle]), 2.0, exclude="robot")[0]
    assert got == pytest.approx(expected, abs=1e-7)


def test_rays_skip_the_excluded_body_and_see_the_others(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, moving_obstacles=[{"name": "bumper", "motion": "pbtest-straight", "speed": 0.0,
                                                    "start": {"x": 0.8, "y": 0.5, "heading": 0.0}}])
    with PybulletWorld(s) as w:
        o, a = np.array([[0.5, 0.5]]), np.array([0.0])
        assert w.ray_distances(o, a, 1.0, exclude="robot")[0] == pytest.approx(0.3 - 0.035, abs=1e-9)
        # the robot's own disc is seen when nothing is excluded: the origin is inside it
        assert w.ray_distances(o, a, 1.0, exclude="")[0] == 0.0
        # wanderers do not sense robots: the ray goes on to the east wall
        assert w.ray_distances(o, a, 1.0, exclude="bumper", include_robots=False)[0] == pytest.approx(0.5, abs=1e-9)
        # the obstacle's own rays skip the obstacle and see the robot
        back = w.ray_distances(np.array([[0.8, 0.5]]), np.array([math.pi]), 1.0, exclude="bumper")[0]
        assert back == pytest.approx(0.3 - 0.035, abs=1e-9)
        with pytest.raises(UnknownNameError, match="bumpr.*did you mean 'bumper'"):
            w.ray_distances(o, a, 1.0, exclude="bumpr")


def test_inner_walls_are_thin_boxes_on_their_segments(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, arena={"width": 1.0, "height": 1.0, "walls": [[[0.7, 0.2], [0.7, 0.8]]]})
    with PybulletWorld(s) as w:
        d = w.ray_distances(np.array([[0.5, 0.5], [0.5, 0.9]]), np.array([0.0, 0.0]), 1.0)
        np.testing.assert_allclose(d, [0.2 - INNER_WALL_THICKNESS / 2, 0.5], atol=1e-9)
        w.set_robot_pose(0.6, 0.5, 0.0)
        for _ in range(20):
            obs, events = w.step(MotorCommand(TOP, TOP))
            if events:
                break
        assert [e.other for e in events] == ["wall:inner0"]
        assert 0.7 - INNER_WALL_THICKNESS / 2 - obs.robot.x >= R - TOL


def test_light_is_the_kinematic_model_and_shadows_are_optional(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, goal={"x": 0.9, "y": 0.5, "radius": 0.1, "light_height": 0.1},
                       static_obstacles={"radius": 0.05, "positions": [[0.7, 0.5]]})
    pts = np.array([[0.9, 0.5], [0.5, 0.5], [0.5, 0.5], [0.5, 0.8]])
    ang = np.array([1.0, 0.0, math.pi, 0.0])
    with PybulletWorld(s) as w:
        got = w.light_intensity(pts, ang)
    # by hand: inside the lit area 1; at d = 0.4 facing the lamp (0.01 + 0.01) / (0.16 + 0.01);
    # facing away the cardioid is 0 and fully blended in (d - R >= R)
    assert got[0] == 1.0
    assert got[1] == pytest.approx(0.02 / 0.17, rel=1e-12)
    assert got[2] == pytest.approx(0.0, abs=1e-12)
    # at (0.5, 0.8), d = 0.5 facing +x: cos phi = 0.4 / 0.5, so 0.02 / 0.26 times (1 + 0.8) / 2
    assert got[3] == pytest.approx(0.02 / 0.26 * 0.9, rel=1e-12)
    with PybulletWorld(s, shadows=True) as w:
        shaded = w.light_intensity(pts, ang)
    assert shaded[1] == 0.0 and shaded[3] == pytest.approx(got[3]) and shaded[3] > 0


# -- collisions ---------------------------------------------------------------------------


@settings(max_examples=40)
@given(st.floats(0.1, 0.9), st.floats(0.1, 0.9), st.floats(-math.pi, math.pi), st.floats(0.3, 1.0))
def test_robot_at_speed_stops_at_what_it_hits_never_inside(pen: PybulletWorld, x: float, y: float,
                                                           heading: float, turn: float) -> None:
    if min(clearances(x, y).values()) < 0.005:
        return
    pen.reset(0)
    pen.set_robot_pose(x, y, heading)
    for k in range(150):
        # an arc opening into a straight line after 5 s, so that it must hit something
        obs, events = pen.step(MotorCommand(TOP * min(1.0, turn + k / 50), TOP))
        free = clearances(obs.robot.x, obs.robot.y)
        assert min(free.values()) >= -TOL, f"inside {min(free, key=free.get)}"
        if events:
            break
    else:
        pytest.fail("no collision after 15 s at top speed")
    hits = [e for e in events if e.kind == "collision"]
    assert hits and all(e.body == "robot" for e in hits) and obs.done
    for e in hits:
        assert -TOL <= free[e.other] <= TOUCH, "stopped at the contact"
    assert min(free, key=free.get) in {e.other for e in hits}


def test_robot_meets_an_obstacle_head_on(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, moving_obstacles=[{"name": "bumper", "motion": "pbtest-straight", "speed": 0.08,
                                                    "start": {"x": 0.8, "y": 0.5, "heading": math.pi}}],
                       robot={"start": {"x": 0.3, "y": 0.5, "heading": 0.0}})
    with PybulletWorld(s) as w:
        for tick in range(100):
            obs, events = w.step(MotorCommand(0.1, 0.1))
            gap = math.hypot(obs.robot.x - obs.obstacles["bumper"].x, obs.robot.y - obs.obstacles["bumper"].y) - 0.07
            assert gap >= -TOL
            if events:
                break
        # closing at 0.18 m/s over a 0.43 m gap: contact during the 24th step (t = 2.39 s)
        assert tick == 23 and -TOL <= gap <= TOUCH
        assert [(e.kind, e.body, e.other) for e in events] == [("collision", "robot", "robot:bumper")]
        assert obs.done


def test_obstacle_contacts_are_its_own_events(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, moving_obstacles=[
        {"name": "a", "motion": "pbtest-straight", "speed": 0.1, "start": {"x": 0.3, "y": 0.2, "heading": 0.0}},
        {"name": "b", "motion": "pbtest-straight", "speed": 0.1, "start": {"x": 0.7, "y": 0.2, "heading": math.pi}},
        {"name": "c", "motion": "pbtest-straight", "speed": 0.1, "start": {"x": 0.85, "y": 0.8, "heading": 0.0}},
    ])
    with PybulletWorld(s) as w:
        seen = []
        for _ in range(30):
            obs, events = w.step(MotorCommand(0.0, 0.0))
            seen += [(e.body, e.other) for e in events]
            assert not obs.done, "obstacle contacts do not end the episode"
            assert obs.obstacles["c"].x <= 1.0 - 0.035 + TOL
        assert ("a", "robot:b") in seen and ("b", "robot:a") in seen and ("c", "wall:east") in seen
        assert all(body != "robot" for body, _ in seen)
        motion_c = w._by_name["c"].motion
        assert "wall:east" in motion_c.hits


def test_goal_and_timeout_are_the_episode_rules_not_the_worlds(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, goal={"x": 0.7, "y": 0.5, "radius": 0.05}, time_limit=3.0)
    rules = EpisodeRules(s)
    with PybulletWorld(s) as w:
        for tick in range(1, 41):
            obs, events = w.step(MotorCommand(0.1, 0.1))
            assert events == [] and not obs.done  # the world reports contacts only
            verdict = rules.judge(tick, obs, events)
            if verdict.outcome is not None:
                break
        # the centre enters the lit area (x >= 0.65) after 1.5 s
        assert verdict.outcome == "success" and [e.kind for e in verdict.events] == ["goal"]
        assert obs.time == pytest.approx(1.5)
        w.reset(0)
        for tick in range(1, 41):
            obs, events = w.step(MotorCommand(0.0, 0.0))
            verdict = rules.judge(tick, obs, events)
            if verdict.outcome is not None:
                break
        assert [e.kind for e in verdict.events] == ["timeout"] and tick == 30 and obs.time == pytest.approx(3.0)


# -- determinism, steps, options ------------------------------------------------------------


def _episode(world: PybulletWorld, seed: int, n: int = 120) -> list[Any]:
    rng = np.random.default_rng(seed)
    out = [world.reset(seed)]
    for _ in range(n):
        l, r = rng.uniform(-0.05, TOP, 2)
        obs, events = world.step(MotorCommand(l, r))
        out.append((obs, events, world.ray_distances(np.array([[obs.robot.x, obs.robot.y]] * 4),
                                                     obs.robot.heading + np.arange(4.0), 0.3).tolist()))
    return out


def test_same_seed_same_episode_in_two_clients_and_after_reset(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, static_obstacles={"count": 4, "radius": 0.03},
                       moving_obstacles=[{"motion": "pbtest-bounce", "count": 2, "speed": 0.1}],
                       robot={"start": {"x": [0.1, 0.9], "y": [0.1, 0.9]}})
    with PybulletWorld(s) as w1, PybulletWorld(s) as w2:
        assert w1.client_id != w2.client_id
        first = _episode(w1, 7)
        assert _episode(w2, 7) == first
        other = _episode(w1, 8)
        assert other != first
        assert _episode(w1, 7) == first, "reset() in the same client replays the episode"
        # both worlds draw the scenario's layout for the seed, as every world does
        assert w1.layout == sample_layout(s, 7)
        assert (first[0].robot.x, first[0].robot.y, first[0].robot.heading) == sample_layout(s, 7).robot


def test_physics_step_is_a_whole_fraction_of_the_control_step(tmp_path: Path) -> None:
    for physics, substeps in ((None, 10), (0.02, 5), (0.03, 3), (0.1, 1)):
        doc: dict[str, Any] = {"name": f"steps{substeps}", "control_step": 0.1}
        if physics is not None:
            doc["physics_step"] = physics
        with PybulletWorld(write_scenario(tmp_path, **doc)) as w:
            assert w.substeps == substeps and w.physics_dt * substeps == pytest.approx(0.1)
            # a straight run is exact whatever the physics step
            obs, _ = w.step(MotorCommand(0.1, 0.1))
            assert obs.robot.x == pytest.approx(0.51, abs=1e-12) and obs.time == pytest.approx(0.1)
            # and so is a turn on the spot
            obs, _ = w.step(MotorCommand(-0.053, 0.053))
            assert obs.robot.heading == pytest.approx(0.2, abs=1e-9)
            assert obs.robot.x == pytest.approx(0.51, abs=1e-12)
    with pytest.raises(ScenarioError, match="physics_step"):
        PybulletWorld(write_scenario(tmp_path, name="bad", control_step=0.1, physics_step=0.2))


def test_arc_ends_on_the_exact_differential_drive_arc(tmp_path: Path) -> None:
    with PybulletWorld(write_scenario(tmp_path)) as w:
        vl, vr = 0.05, 0.1
        for _ in range(10):
            obs, _ = w.step(MotorCommand(vl, vr))
    v, omega = (vl + vr) / 2, (vr - vl) / 0.053
    theta = omega * 1.0
    assert obs.robot.heading == pytest.approx(math.atan2(math.sin(theta), math.cos(theta)), abs=1e-9)
    assert obs.robot.x == pytest.approx(0.5 + v / omega * math.sin(theta), abs=1e-9)
    assert obs.robot.y == pytest.approx(0.5 + v / omega * (1 - math.cos(theta)), abs=1e-9)


def test_wheel_speeds_are_clipped_like_the_kinematic_world(tmp_path: Path) -> None:
    with PybulletWorld(write_scenario(tmp_path)) as w:
        obs, _ = w.step(MotorCommand(5.0, float("inf")))
        assert obs.robot.x == pytest.approx(0.5 + TOP * 0.1, abs=1e-12)
        obs, _ = w.step(MotorCommand(float("nan"), float("nan")))
        assert obs.robot.x == pytest.approx(0.5 + TOP * 0.1, abs=1e-12)


def test_unknown_motion_is_an_input_error_with_a_suggestion(tmp_path: Path) -> None:
    s = write_scenario(tmp_path, moving_obstacles=[{"motion": "pbtest-straigth"}])
    with pytest.raises(UnknownNameError, match=r"moving_obstacles\[0\]\.motion.*did you mean 'pbtest-straight'"):
        PybulletWorld(s)


def test_gui_request_without_display_falls_back_to_direct(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BAYESARB_PYBULLET_GUI", "1")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.warns(RuntimeWarning, match="no display"):
        w = PybulletWorld(write_scenario(tmp_path))
    with w:
        assert w.gui is False
        assert w.step(MotorCommand(0.1, 0.1))[0].robot.x == pytest.approx(0.51)


def test_closed_world_refuses_work_and_closes_once(tmp_path: Path) -> None:
    w = PybulletWorld(write_scenario(tmp_path))
    w.close()
    w.close()
    assert w.client_id == -1
    with pytest.raises(RuntimeError, match="closed"):
        w.step(MotorCommand(0.0, 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        del w
