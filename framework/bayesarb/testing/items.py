"""Conformance checks for the plain registered items: behaviors, sensors, perceptions,
motions (``check_world``, ``check_engine`` and ``check_behavior_network`` live beside).

Each takes the registered factory, builds the item the way the control loop does and
drives it through its contract on a small stand-in world (:class:`PenWorld`: a 1 m pen,
no obstacles, the goal light in a corner), raising :class:`AssertionError` with a message
that names the item and what is wrong::

    from bayesarb.testing import check_behavior
    check_behavior(Wait)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..bayesnet import Evidence
from ..interfaces import NO_BEHAVIOR, Behavior, Motion, MotorCommand, Percept, Perception, Pose, Sensor, World

__all__ = ["PenWorld", "check_behavior", "check_sensor", "check_perception", "check_motion", "khepera_readings"]

_TOL = 1e-9


class PenWorld(World):
    """A stand-in world for item checks: a ``size`` × ``size`` m pen with nothing in it
    but walls, and a goal light at ``light`` (light falls off as 1 / (1 + (d / 0.2)²),
    times the cosine between a sensor's direction and the light, floored at 0). The
    robot sits at ``pose`` and is moved by :meth:`place`; ``step`` integrates a
    differential drive (wheel distance 0.053 m) and reports no events."""

    name = "pen"

    def __init__(self, pose: Pose = Pose(0.3, 0.3, 0.0), size: float = 1.0,
                 light: tuple[float, float] = (0.85, 0.85)) -> None:
        self.size = float(size)
        self.light = light
        self.time = 0.0
        self._pose = pose

    def place(self, pose: Pose) -> None:
        self._pose = pose

    def reset(self, seed: int) -> Any:
        from ..interfaces import Observation

        self.time = 0.0
        return Observation(0.0, self._pose)

    def step(self, command: MotorCommand) -> Any:
        from ..interfaces import Observation

        p, dt = self._pose, self.dt
        v, w = (command.left + command.right) / 2, (command.right - command.left) / 0.053
        self._pose = Pose(p.x + v * math.cos(p.heading) * dt, p.y + v * math.sin(p.heading) * dt, p.heading + w * dt)
        self.time += dt
        return Observation(self.time, self._pose), []

    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float,
                      exclude: str = "robot") -> np.ndarray:
        origins = np.asarray(origins, dtype=float).reshape(-1, 2)
        angles = np.asarray(angles, dtype=float).reshape(-1)
        c, s = np.cos(angles), np.sin(angles)
        out = np.full(len(angles), np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            for axis, d in ((0, c), (1, s)):
                pos = origins[:, axis]
                for wall in (0.0, self.size):
                    t = (wall - pos) / d
                    t = np.where(t > 0, t, np.inf)
                    out = np.minimum(out, t)
        return np.where(out <= max_range, out, np.inf)

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        angles = np.asarray(angles, dtype=float).reshape(-1)
        dx, dy = self.light[0] - points[:, 0], self.light[1] - points[:, 1]
        d = np.hypot(dx, dy)
        facing = np.maximum(0.0, np.cos(np.arctan2(dy, dx) - angles))
        return facing / (1.0 + (d / 0.2) ** 2)

    @property
    def robot_pose(self) -> Pose:
        return self._pose


_POSES = (Pose(0.3, 0.3, 0.0), Pose(0.06, 0.5, math.pi), Pose(0.8, 0.8, math.pi / 4), Pose(0.5, 0.94, 1.5))


def _fail(what: str, message: str) -> AssertionError:
    return AssertionError(f"{what}: {message}")


def _finite_command(cmd: Any, what: str, max_speed: float | None = None) -> None:
    if not isinstance(cmd, MotorCommand):
        raise _fail(what, f"must return a MotorCommand, got {type(cmd).__name__}")
    for side in ("left", "right"):
        v = getattr(cmd, side)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _fail(what, f"{side} wheel speed must be a finite number, got {v!r}")
        if max_speed is not None and abs(v) > max_speed + _TOL:
            raise _fail(what, f"{side} wheel speed {v} exceeds max_speed {max_speed}")


def khepera_readings(seed: int = 0, n: int = 6) -> list[dict[str, np.ndarray]]:
    """``n`` seeded sensor readings like the Khepera kit's (``ir`` and ``light``, eight
    values each in 0..1023), from free space to a close obstacle."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        ir = rng.uniform(0, 60, size=8)
        if k % 2:
            ir[rng.integers(0, 8)] = rng.uniform(300, 1023)
        out.append({"ir": ir, "light": rng.uniform(0, 1023, size=8)})
    return out


def check_behavior(factory: Callable[..., Behavior], params: Mapping[str, Any] | None = None,
                   readings: list[Mapping[str, np.ndarray]] | None = None, max_speed: float = 0.12,
                   ticks: int = 12) -> None:
    """Check a behavior factory: ``factory(**params)`` builds a :class:`Behavior`; its
    lifecycle calls exist and return nothing; ``command`` gives finite wheel speeds
    within ``max_speed``; and two instances driven through the same episode (reset,
    selected, ``ticks`` commands, deselected, selected again) issue the same commands
    (a behavior is deterministic given its readings and its lifecycle)."""
    what = f"check_behavior({getattr(factory, '__name__', factory)!s})"
    readings = list(readings or khepera_readings())
    runs = []
    for _ in range(2):
        b = factory(**dict(params or {}))
        if not isinstance(b, Behavior):
            raise _fail(what, f"the factory must build a bayesarb.interfaces.Behavior, got {type(b).__name__}")
        commands = []
        for episode in range(2):
            reset: Callable[[], object] = b.reset  # typed to return None; a faulty plugin's may not
            if reset() is not None:
                raise _fail(what, "reset() must return None")
            b.on_selected()
            for t in range(ticks):
                cmd = b.command(readings[t % len(readings)], max_speed)
                _finite_command(cmd, what, max_speed)
                commands.append((cmd.left, cmd.right))
                if t == ticks // 2:
                    b.on_deselected()
                    b.on_selected()
            b.on_deselected()
        runs.append(commands)
    if runs[0] != runs[1]:
        raise _fail(what, "two instances given the same readings and lifecycle calls issued different commands")
    half = len(runs[0]) // 2
    if runs[0][:half] != runs[0][half:]:
        raise _fail(what, "the second episode differs from the first: reset() must forget the last episode")


def check_sensor(factory: Callable[..., Sensor], params: Mapping[str, Any] | None = None,
                 world: World | None = None) -> None:
    """Check a sensor factory: ``factory(noise=0.0, **params)`` and
    ``factory(noise=0.05, **params)`` build a :class:`Sensor` with a positive ``size``;
    every reading has shape ``(size,)`` with finite values in ``[0, full_scale]``;
    without noise a reading does not depend on the generator; with noise the same seed
    gives the same reading."""
    what = f"check_sensor({getattr(factory, '__name__', factory)!s})"
    pen = world if world is not None else PenWorld()
    quiet = factory(noise=0.0, **dict(params or {}))
    noisy = factory(noise=0.05, **dict(params or {}))
    for s in (quiet, noisy):
        if not isinstance(s, Sensor):
            raise _fail(what, f"the factory must build a bayesarb.interfaces.Sensor, got {type(s).__name__}")
        if not isinstance(s.size, int) or s.size < 1:
            raise _fail(what, f"size must be a positive int, got {s.size!r}")
    for pose in _POSES:
        if isinstance(pen, PenWorld):
            pen.place(pose)
        for s in (quiet, noisy):
            r = np.asarray(s.read(pen, np.random.default_rng(3)))
            if r.shape != (s.size,):
                raise _fail(what, f"a reading must have shape ({s.size},), got {r.shape}")
            if not np.all(np.isfinite(r)) or np.any(r < -_TOL) or np.any(r > s.full_scale + _TOL):
                raise _fail(what, f"readings must be finite and in [0, {s.full_scale}], got {r.tolist()}")
        a = np.asarray(quiet.read(pen, np.random.default_rng(1)))
        b = np.asarray(quiet.read(pen, np.random.default_rng(2)))
        if not np.array_equal(a, b):
            raise _fail(what, "with noise=0 a reading must not depend on the random generator")
        a = np.asarray(noisy.read(pen, np.random.default_rng(7)))
        b = np.asarray(noisy.read(pen, np.random.default_rng(7)))
        if not np.array_equal(a, b):
            raise _fail(what, "the same generator seed must give the same noisy reading (draw noise from rng only)")


def _sensor_readings(perception: Perception, seed: int) -> list[dict[str, np.ndarray]]:
    from ..plugins import get_host

    host = get_host()
    pen = PenWorld()
    rows = []
    rng = np.random.default_rng(seed)
    sensors = {name: host.create("sensor", name, noise=0.05) for name in perception.sensors}
    for pose in _POSES * 2:
        pen.place(pose)
        rows.append({name: np.asarray(s.read(pen, rng), dtype=float) for name, s in sensors.items()})
    return rows


def check_perception(factory: Callable[..., Perception], params: Mapping[str, Any] | None = None,
                     readings: list[Mapping[str, np.ndarray]] | None = None) -> None:
    """Check a perception factory against the :class:`Perception` contract: ``perceive``
    returns a :class:`Percept` (a frozenset of proposition names and an
    :class:`Evidence`); declared ``propositions`` cover every proposition it makes true;
    declared ``evidence_nodes`` cover its evidence, soft vectors have one finite,
    non-negative, not-all-zero likelihood per state and hard evidence names a state;
    every ``reported_behaviors`` entry comes back as itself on ``previous_behavior_node``
    and "nothing selected" as :data:`NO_BEHAVIOR`; after ``reset()`` the same readings
    give the same percepts. Readings default to the perception's own sensors (built
    through the plugin host) read in :class:`PenWorld`."""
    what = f"check_perception({getattr(factory, '__name__', factory)!s})"
    p = factory(**dict(params or {}))
    if not isinstance(p, Perception):
        raise _fail(what, f"the factory must build a bayesarb.interfaces.Perception, got {type(p).__name__}")
    if not p.sensors or not all(isinstance(s, str) and s for s in p.sensors):
        raise _fail(what, f"sensors must name the sensors it reads, got {p.sensors!r}")
    rows = list(readings) if readings is not None else _sensor_readings(p, 0)
    node = p.previous_behavior_node
    reported = list(p.reported_behaviors or ())
    if node is not None and p.reported_behaviors is None:
        raise _fail(what, f"previous_behavior_node is {node!r}: reported_behaviors must list what it reports")

    def episode() -> list[tuple[Any, ...]]:
        p.reset()
        out = []
        for t, r in enumerate(rows):
            prev = None if t == 0 or not reported else reported[t % len(reported)]
            percept = p.perceive(r, prev)
            _check_percept(percept, p, what, prev)
            out.append((percept.propositions, dict(percept.evidence.hard),
                        {k: np.asarray(v, dtype=float).tolist() for k, v in percept.evidence.soft.items()}))
        return out

    first = episode()
    if episode() != first:
        raise _fail(what, "after reset() the same readings gave different percepts: reset must forget the history")


def _check_percept(percept: Any, p: Perception, what: str, prev: str | None) -> None:
    if not isinstance(percept, Percept):
        raise _fail(what, f"perceive() must return a Percept, got {type(percept).__name__}")
    if not isinstance(percept.propositions, frozenset) or not all(isinstance(x, str) for x in percept.propositions):
        raise _fail(what, "Percept.propositions must be a frozenset of proposition names")
    if p.propositions is not None and not percept.propositions <= set(p.propositions):
        extra = sorted(percept.propositions - set(p.propositions))
        raise _fail(what, f"made {extra} true, which its declared propositions do not list")
    ev = percept.evidence
    if not isinstance(ev, Evidence):
        raise _fail(what, f"Percept.evidence must be an Evidence, got {type(ev).__name__}")
    declared = p.evidence_nodes
    for name, vec in ev.soft.items():
        arr = np.asarray(vec, dtype=float)
        if arr.ndim != 1 or not np.all(np.isfinite(arr)) or np.any(arr < 0) or not arr.sum() > 0:
            raise _fail(what, f"soft evidence on '{name}' must be finite, non-negative and not all zero: {arr.tolist()}")
        if declared is not None:
            if name not in declared:
                raise _fail(what, f"gives evidence on '{name}', which its declared evidence_nodes do not list")
            if len(arr) != len(declared[name]):
                raise _fail(what, f"soft evidence on '{name}' has {len(arr)} values for {len(declared[name])} states")
    for name, state in ev.hard.items():
        if declared is not None:
            if name not in declared:
                raise _fail(what, f"gives evidence on '{name}', which its declared evidence_nodes do not list")
            if state not in declared[name]:
                raise _fail(what, f"hard evidence {name}={state!r} is not one of the states {list(declared[name])}")
    node = p.previous_behavior_node
    if node is not None:
        want = NO_BEHAVIOR if prev is None else prev
        if ev.hard.get(node) != want:
            raise _fail(what, f"previous behavior {prev!r} must be reported as {node}={want!r}, "
                        f"got {ev.hard.get(node)!r}")


def check_motion(factory: Callable[..., Motion], params: Mapping[str, Any] | None = None, speed: float = 0.08,
                 steps: int = 40) -> None:
    """Check a motion factory: ``factory(speed=speed, **params)`` builds a
    :class:`Motion`; driven for ``steps`` control steps in :class:`PenWorld` it gives
    finite wheel speeds; two instances reset with generators of the same seed drive the
    same way."""
    what = f"check_motion({getattr(factory, '__name__', factory)!s})"
    runs = []
    for _ in range(2):
        m = factory(speed=speed, **dict(params or {}))
        if not isinstance(m, Motion):
            raise _fail(what, f"the factory must build a bayesarb.interfaces.Motion, got {type(m).__name__}")
        world = PenWorld(pose=Pose(0.5, 0.5, 0.3))
        m.reset(np.random.default_rng(11))
        pose, out = world.robot_pose, []
        for k in range(steps):
            cmd = m.command(pose, world, k * world.dt)
            _finite_command(cmd, what)
            out.append((cmd.left, cmd.right))
            obs, _ = world.step(cmd)
            pose = obs.robot
        runs.append(out)
    if runs[0] != runs[1]:
        raise _fail(what, "two motions reset with the same seed drove differently (draw randomness from rng only)")
