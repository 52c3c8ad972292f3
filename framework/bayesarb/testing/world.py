"""``check_world``: a conformance check for World plugins (like Gymnasium's ``check_env``).

Plugin authors run it on their own world::

    from bayesarb.testing import check_world
    from bayesarb.testing.world import arena_scenario

    check_world(MyWorld, arena_scenario())

It raises :class:`AssertionError` with a message naming what is wrong.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any, NoReturn

import numpy as np

from ..interfaces import Event, MotorCommand, Observation, Pose, World
from ..scenario import Scenario, check_geometry, sample_layout

__all__ = ["check_world", "arena_scenario", "EVENT_KINDS"]

EVENT_KINDS = frozenset({"collision", "goal", "timeout"})
_TOL = 1e-9


def arena_scenario(**overrides: Any) -> Scenario:
    """A small valid scenario for world checks: the 1 m pen, two cylinders, one wanderer,
    one parked robot, the goal light in a corner. Top-level keys in ``overrides`` replace
    the defaults (a dict, as in a scenario file). The behavior network file is not
    opened by worlds, so it need not exist."""
    doc: dict[str, Any] = {
        "name": "check-world",
        "arena": {"width": 1.0, "height": 1.0},
        "static_obstacles": {"positions": [[0.5, 0.5], [0.3, 0.75]], "radius": 0.03},
        "moving_obstacles": [
            {"name": "wanderer", "motion": "wander", "speed": 0.08, "start": {"x": 0.8, "y": 0.2, "heading": 1.0}},
            {"name": "parked", "motion": "still", "speed": 0.0, "start": {"x": 0.2, "y": 0.5, "heading": 0.0}},
        ],
        "goal": {"x": 0.9, "y": 0.9, "radius": 0.1},
        "robot": {"start": {"x": [0.1, 0.4], "y": [0.1, 0.3]}},
        "time_limit": 30.0,
        "control_step": 0.1,
        "controller": {"behavior_network": "unused-by-worlds.yaml"},
    }
    doc.update(overrides)
    scenario = Scenario.model_validate(doc)
    check_geometry(scenario)
    return scenario


def _fail(world: Any, message: str) -> NoReturn:
    raise AssertionError(f"check_world({type(world).__name__}): {message}")


def _pose_tuple(p: Pose) -> tuple[float, float, float]:
    return (float(p.x), float(p.y), float(p.heading))


def _obs_key(obs: Observation) -> tuple[Any, ...]:
    return (float(obs.time), _pose_tuple(obs.robot),
            tuple(sorted((k, _pose_tuple(v)) for k, v in obs.obstacles.items())), bool(obs.done))


def _ev_key(events: Iterable[Event]) -> tuple[Any, ...]:
    return tuple((e.kind, round(float(e.time), 9), e.body, e.other) for e in events)


def _commands(seed: int, n: int, top: float) -> list[MotorCommand]:
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xC0DE]))
    wheels = rng.uniform(-top, top, size=(n, 2))
    return [MotorCommand(float(a), float(b)) for a, b in wheels]


def _check_observation(world: Any, obs: Any, scenario: Scenario, where: str) -> None:
    if not isinstance(obs, Observation):
        _fail(world, f"{where} returned {type(obs).__name__}, expected an Observation")
    if not isinstance(obs.robot, Pose):
        _fail(world, f"{where}: observation.robot is {type(obs.robot).__name__}, expected a Pose")
    names = set(scenario.moving_obstacle_names())
    if set(obs.obstacles) != names:
        _fail(world, f"{where}: observation.obstacles names {sorted(obs.obstacles)}, the scenario has {sorted(names)}")
    for name, pose in obs.obstacles.items():
        if not isinstance(pose, Pose):
            _fail(world, f"{where}: obstacle '{name}' pose is {type(pose).__name__}, expected a Pose")
    for p in (obs.robot, *obs.obstacles.values()):
        if not all(math.isfinite(v) for v in _pose_tuple(p)):
            _fail(world, f"{where}: a pose is not finite: {p}")


def _check_events(world: Any, events: Any, t: float, where: str) -> None:
    if not isinstance(events, list):
        _fail(world, f"{where}: events must be a list, got {type(events).__name__}")
    for e in events:
        if not isinstance(e, Event):
            _fail(world, f"{where}: event {e!r} is not an Event")
        if e.kind not in EVENT_KINDS:
            _fail(world, f"{where}: unknown event kind {e.kind!r}; expected one of {sorted(EVENT_KINDS)}")
        if e.kind == "collision" and not (isinstance(e.other, str) and e.other):
            _fail(world, f"{where}: a collision event must name what was hit (other), got {e.other!r}")
        if not isinstance(e.body, str) or not e.body:
            _fail(world, f"{where}: event body must name a body, got {e.body!r}")
        if abs(float(e.time) - t) > 1e-6:
            _fail(world, f"{where}: event time {e.time} differs from the observation's time {t}")


def _check_sensors(world: Any, host: Any, where: str) -> None:
    rng = np.random.default_rng(0)
    for name in ("ir", "light"):
        try:
            item = host.get("sensor", name)
        except Exception:  # the Khepera kit is not installed: nothing to check here
            continue
        for noise in (0.0, 0.05):
            sensor = item.factory(noise=noise)
            reading = np.asarray(sensor.read(world, rng), dtype=float)
            if reading.shape != (sensor.size,):
                _fail(world, f"{where}: sensor '{name}' gave shape {reading.shape}, expected ({sensor.size},)")
            if not np.all(np.isfinite(reading)) or reading.min() < 0 or reading.max() > sensor.full_scale:
                _fail(world, f"{where}: sensor '{name}' reading outside [0, {sensor.full_scale}]: {reading.tolist()}")
    pose = world.robot_pose
    angles = pose.heading + np.linspace(-math.pi, math.pi, 9)[:-1]
    origins = np.tile([pose.x, pose.y], (len(angles), 1))
    d = np.asarray(world.ray_distances(origins, angles, 0.3, exclude="robot"), dtype=float)
    if d.shape != (len(angles),):
        _fail(world, f"{where}: ray_distances gave shape {d.shape} for {len(angles)} rays")
    if np.any(np.isnan(d)) or np.any(d < 0) or np.any(np.isfinite(d) & (d > 0.3 + 1e-9)):
        _fail(world, f"{where}: ray distances must be in [0, max_range] or inf: {d.tolist()}")
    light = np.asarray(world.light_intensity(origins, angles), dtype=float)
    if light.shape != (len(angles),) or np.any(~np.isfinite(light)) or light.min() < 0 or light.max() > 1:
        _fail(world, f"{where}: light_intensity must give ({len(angles)},) values in [0, 1]: {light.tolist()}")


def check_world(world_factory: Callable[[Scenario], World], scenario: Scenario, seeds: Iterable[int] = (0, 1),
                steps: int = 40, host: Any = None) -> None:
    """Check a World plugin against the contract; raise ``AssertionError`` on a violation.

    For each seed: two fresh worlds reset from the same seed and driven by the same
    seeded random commands give identical observations and events (within 1e-9); reset
    places the robot where :func:`~bayesarb.scenario.sample_layout` says; observations
    and events have the right types, kinds and names; time advances by ``dt`` (the
    scenario's control step); sensor readings (the kit's ``ir`` and ``light`` if
    installed), ray distances and light values stay in range; and driving the robot
    straight at top speed ends in a collision event for ``"robot"`` naming what it hit,
    with the robot left inside the pen and outside every cylinder.
    """
    if host is None:
        from ..plugins import get_host

        host = get_host()
    # enough time for the collision drive, whatever the scenario's limit
    scenario = scenario.model_copy(update={"time_limit": max(scenario.time_limit, 1000.0)})
    top = float(scenario.robot.max_speed)
    for seed in seeds:
        worlds = [world_factory(scenario), world_factory(scenario)]
        try:
            w0 = worlds[0]
            if not isinstance(w0, World):
                _fail(w0, f"the factory returned {type(w0).__name__}, not a bayesarb.interfaces.World")
            if abs(float(w0.dt) - scenario.control_step) > 1e-12:
                _fail(w0, f"dt is {w0.dt}, the scenario's control_step is {scenario.control_step}")
            first = [w.reset(int(seed)) for w in worlds]
            where = f"seed {seed}: reset"
            _check_observation(w0, first[0], scenario, where)
            if _obs_key(first[0]) != _obs_key(first[1]):
                _fail(w0, f"{where} is not deterministic: {first[0]} != {first[1]}")
            layout = sample_layout(scenario, int(seed))
            rp = first[0].robot
            if math.hypot(rp.x - layout.robot[0], rp.y - layout.robot[1]) > 1e-6:
                _fail(w0, f"{where}: robot starts at ({rp.x}, {rp.y}), sample_layout says {layout.robot[:2]}")
            if abs(float(first[0].time)) > 1e-12:
                _fail(w0, f"{where}: time after reset is {first[0].time}, expected 0")
            _check_sensors(w0, host, where)
            # determinism of step and the observation/event contract
            t = 0.0
            for k, cmd in enumerate(_commands(int(seed), steps, top)):
                where = f"seed {seed}: step {k}"
                out = [w.step(cmd) for w in worlds]
                for o in out:
                    if not (isinstance(o, tuple) and len(o) == 2):
                        _fail(w0, f"{where}: step must return (observation, events), got {type(o).__name__}")
                (o0, e0), (o1, e1) = out
                t += scenario.control_step
                _check_observation(w0, o0, scenario, where)
                _check_events(w0, e0, float(o0.time), where)
                if abs(float(o0.time) - t) > 1e-6:
                    _fail(w0, f"{where}: time is {o0.time}, expected {t} (time advances by dt each step)")
                if not _close(_obs_key(o0), _obs_key(o1)) or _ev_key(e0) != _ev_key(e1):
                    _fail(w0, f"{where}: same seed and commands gave different results:\n  {o0}\n  {o1}\n"
                              f"  {e0}\n  {e1}")
            _check_sensors(w0, host, f"seed {seed}: after {steps} steps")
            _check_collision(world_factory, scenario, int(seed), host)
        finally:
            for w in worlds:
                w.close()


def _close(a: Any, b: Any) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= _TOL
    return bool(a == b)


def _check_collision(world_factory: Callable[[Scenario], World], scenario: Scenario, seed: int, host: Any) -> None:
    """Drive straight at top speed: the pen is closed, so the robot must hit something."""
    world = world_factory(scenario)
    try:
        world.reset(seed)
        layout = sample_layout(scenario, seed)
        top = float(scenario.robot.max_speed)
        r = scenario.robot.diameter / 2
        diag = math.hypot(scenario.arena.width, scenario.arena.height)
        budget = int(math.ceil(diag / (top * scenario.control_step))) + 20
        hit: Event | None = None
        for k in range(budget):
            obs, events = world.step(MotorCommand(top, top))
            _check_events(world, events, float(obs.time), f"seed {seed}: collision drive, step {k}")
            hits = [e for e in events if e.kind == "collision" and e.body == "robot"]
            if hits:
                hit = hits[0]
                break
        if hit is None:
            _fail(world, f"seed {seed}: drove straight at {top} m/s for {budget} steps in a closed pen "
                         "without a collision event for 'robot'")
        p = obs.robot
        tol = 1e-6
        w, h = scenario.arena.width, scenario.arena.height
        if not (r - tol <= p.x <= w - r + tol and r - tol <= p.y <= h - r + tol):
            _fail(world, f"seed {seed}: after hitting {hit.other!r} the robot at ({p.x:.6f}, {p.y:.6f}) overlaps a wall")
        for c in layout.cylinders:
            if math.hypot(p.x - c.x, p.y - c.y) < r + c.radius - tol:
                _fail(world, f"seed {seed}: after hitting {hit.other!r} the robot is inside {c.name}")
        known = _known_names(scenario, layout)
        if hit.other not in known:
            _fail(world, f"seed {seed}: collision names {hit.other!r}; expected one of {sorted(known)}")
    finally:
        world.close()


def _known_names(scenario: Scenario, layout: Any) -> set[str]:
    names = {"wall:south", "wall:east", "wall:north", "wall:west"}
    names |= {f"wall:inner{i}" for i in range(len(scenario.arena.walls))}
    names |= {c.name for c in layout.cylinders}
    names |= {f"robot:{n}" for n in scenario.moving_obstacle_names()}
    return names

