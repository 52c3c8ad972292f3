"""How moving obstacles drive: ``wander``, ``waypoints``, ``straight`` and ``still``.

Each is a :class:`~bayesarb.interfaces.Motion` built as ``factory(speed=..., **params)``,
and a :class:`~bayesarb.interfaces.BindableMotion`: worlds that know more call
``bind(name=, radius=, wheel_distance=, dt=)`` before ``reset(rng)`` (both built-in
worlds do); without it the Khepera II's defaults apply. The driving ones are also
:class:`~bayesarb.interfaces.CollisionAwareMotion`: a world calls
``notify_collision(other)`` after the obstacle bumped into something, and they turn away.

Sensing motions (``wander``, ``straight``) are :class:`~bayesarb.interfaces.RaySensingMotion`:
they say which rays they want (``rim_rays``) and choose from the distances
(``command_from_rays``), so a world may cast every obstacle's rays in one query; their
``command(pose, world, time)`` casts them itself. Either way the rays go through
``static_ray_distances`` on a world that has it
(:class:`~bayesarb.interfaces.RobotBlindRays`): they see walls and cylinders but not
robots, so they can run into the controlled robot, as in the paper's experiment. On
another world they see everything but their own body.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from bayesarb.interfaces import Motion, MotorCommand, Pose, RobotBlindRays, World

from ._params import build, in_range
from .sensors import KHEPERA_RADIUS

__all__ = ["Wander", "Waypoints", "Straight", "Still", "make_motion"]


#: the Khepera II's wheel distance (m) and a 10 Hz control step (s): with its radius,
#: what a motion assumes until a world binds it to its body
_KHEPERA_WHEEL_DISTANCE, _DEFAULT_DT = 0.053, 0.1
#: rad: a turn in place toward a target heading ends within this of it
_HEADING_TOLERANCE = 1e-3
#: m/s: wheel speeds are scaled by the speed limit; below this it counts as standing
_MIN_SPEED = 1e-12


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class _Driving(Motion):
    def __init__(self, speed: float = 0.08) -> None:
        if not float(speed) >= 0.0:
            raise ValueError(f"speed must be >= 0, got {speed!r}")
        self.speed = float(speed)
        self.body = ""
        self.radius = KHEPERA_RADIUS
        self.wheel_distance = _KHEPERA_WHEEL_DISTANCE
        self.dt = _DEFAULT_DT
        self.rng = np.random.default_rng(0)
        self._world: World | None = None  # the world _robot_blind was checked for
        self._robot_blind = False

    def bind(self, name: str, radius: float, wheel_distance: float, dt: float) -> None:
        self.body, self.radius, self.wheel_distance, self.dt = name, float(radius), float(wheel_distance), float(dt)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def notify_collision(self, other: str) -> None:
        """The world reports a bump; by default nothing changes."""

    def _rays(self, world: World, pose: Pose, offsets: np.ndarray, max_range: float) -> list[float]:
        """Distances along rays from the body's rim at ``offsets`` from its heading (each
        ray points the way its origin sits), blind to robots where the world allows it."""
        if world is not self._world:  # check the capability once per world
            self._world, self._robot_blind = world, isinstance(world, RobotBlindRays)
        angles = pose.heading + offsets
        origins = np.empty((len(angles), 2))
        origins[:, 0] = pose.x + self.radius * np.cos(angles)
        origins[:, 1] = pose.y + self.radius * np.sin(angles)
        if self._robot_blind:
            return world.static_ray_distances(origins, angles, max_range).tolist()  # type: ignore[attr-defined]
        return world.ray_distances(origins, angles, max_range, exclude=self.body or "robot").tolist()

    def _spin(self, rate: float) -> MotorCommand:
        """Rotate in place at ``rate`` rad/s, limited to what the wheels allow at ``speed``."""
        w_max = 2.0 * self.speed / self.wheel_distance
        w = max(-w_max, min(w_max, rate))
        s = w * self.wheel_distance / 2.0
        return MotorCommand(-s, s)

    def _drive(self, v: float, omega: float) -> MotorCommand:
        s = omega * self.wheel_distance / 2.0
        left, right = v - s, v + s
        scale = max(1.0, abs(left) / max(self.speed, _MIN_SPEED), abs(right) / max(self.speed, _MIN_SPEED))
        return MotorCommand(left / scale, right / scale)


class _Sensing(_Driving):
    """A driving motion that chooses from ray distances (see the module docstring)."""

    def rim_rays(self, pose: Pose) -> tuple[np.ndarray, float] | None:
        raise NotImplementedError

    def command_from_rays(self, pose: Pose, distances: Sequence[float] | None, time: float) -> MotorCommand:
        raise NotImplementedError

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        request = self.rim_rays(pose)
        distances = None if request is None else self._rays(world, pose, *request)
        return self.command_from_rays(pose, distances, time)


class Still(Motion):
    """Stands where it started (a parked robot)."""

    name = "still"

    def __init__(self, speed: float = 0.0) -> None:
        self.speed = float(speed)

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class Straight(_Sensing):
    """Keeps its heading at ``speed``; at a wall or cylinder it turns back (rotates by π in
    place) and drives the other way. For head-on, same-direction and crossing cases.

    Args:
        speed: m/s.
        turn_distance: start turning back when a forward ray sees a wall or cylinder this
            close to the body's edge (default 0.03 m).
    """

    name = "straight"
    _OFFSETS = np.radians([-30.0, 0.0, 30.0])

    def __init__(self, speed: float = 0.08, turn_distance: float = 0.03) -> None:
        super().__init__(speed)
        self.turn_distance = in_range("turn_distance", turn_distance, 0, 10)
        self._target: float | None = None
        self._bumped = False

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self._target = None
        self._bumped = False

    def notify_collision(self, other: str) -> None:
        # a bump into anything (also a robot it cannot see) makes it turn back
        if self._target is None:
            self._bumped = True

    def rim_rays(self, pose: Pose) -> tuple[np.ndarray, float] | None:
        # it looks ahead only while driving, not while turning back
        return (self._OFFSETS, self.turn_distance) if self._target is None else None

    def command_from_rays(self, pose: Pose, distances: Sequence[float] | None, time: float) -> MotorCommand:
        bumped, self._bumped = self._bumped, False
        if self._target is None:
            if bumped or (distances is not None and any(math.isfinite(d) for d in distances)):
                self._target = _wrap(pose.heading + math.pi)
        if self._target is not None:
            err = _wrap(self._target - pose.heading)
            if abs(err) < _HEADING_TOLERANCE:
                self._target = None
            else:
                return self._spin(err / self.dt)
        return MotorCommand(self.speed, self.speed)


class Waypoints(_Driving):
    """Drives through ``points`` in order (then stops, or starts again with ``loop``).

    It turns in place toward the next point when it is more than 0.5 rad off, steers
    proportionally otherwise, and slows so as to stop on the last point. It does not
    sense anything: a scripted path.
    """

    name = "waypoints"
    #: rad: further off the next point than this, it turns in place before driving on
    TURN_IN_PLACE = 0.5

    def __init__(self, speed: float = 0.08, points: Sequence[Sequence[float]] = (), loop: bool = False,
                 tolerance: float = 0.005) -> None:
        super().__init__(speed)
        pts = [tuple(float(c) for c in p) for p in points]
        if not pts or any(len(p) != 2 for p in pts):
            raise ValueError("points must be a non-empty list of [x, y] pairs")
        self.points = pts
        self.loop = bool(loop)
        self.tolerance = in_range("tolerance", tolerance, 0, 10, lo_open=True)
        self.index = 0

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self.index = 0

    def arena_problem(self, width: float, height: float) -> tuple[str, str] | None:
        """The first point outside the arena: the obstacle would drive into its wall
        toward it, for ever (:class:`~bayesarb.interfaces.ArenaCheckedMotion`)."""
        for k, (x, y) in enumerate(self.points):
            if not (math.isfinite(x) and math.isfinite(y) and 0.0 <= x <= width and 0.0 <= y <= height):
                return f"points[{k}]", f"[{x:g}, {y:g}] lies outside the arena ({width:g} x {height:g} m)"
        return None

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        while self.index < len(self.points):
            tx, ty = self.points[self.index]
            dist = math.hypot(tx - pose.x, ty - pose.y)
            if dist > self.tolerance:
                break
            self.index += 1
            if self.index == len(self.points) and self.loop:
                self.index = 0
                if len(self.points) == 1:
                    return MotorCommand(0.0, 0.0)
        else:
            return MotorCommand(0.0, 0.0)
        err = _wrap(math.atan2(ty - pose.y, tx - pose.x) - pose.heading)
        if abs(err) > self.TURN_IN_PLACE:
            return self._spin(err / self.dt)
        v = min(self.speed, dist / self.dt)
        return self._drive(v, err / self.dt)


class Wander(_Sensing):
    """Wanders at ``speed``, avoiding walls and static cylinders; blind to robots.

    Seven rays (−90°…90°) reach ``sense_range`` from the body's edge. When one of the
    forward rays (±45°) sees something within ``avoid_distance`` it rotates in place
    toward the more open side until the way is clear; otherwise it drives forward on a
    seeded random course: its turn rate follows a mean-reverting random walk with
    standard deviation ``turn_noise`` rad/s. After a bump (for example into another
    robot, which it cannot see) it turns away by a random angle.
    """

    name = "wander"
    #: the rays, from its right (−90°) to its left (90°)
    _OFFSETS = np.radians([-90.0, -45.0, -20.0, 0.0, 20.0, 45.0, 90.0])
    _FRONT = (1, 2, 3, 4, 5)   # the forward rays (±45°): what blocks the way
    _RIGHT, _LEFT = 0, 6       # the side rays
    #: 1/s: how fast the random turn rate reverts to 0 (the Ornstein-Uhlenbeck process's rate)
    TURN_REVERSION = 1.0
    #: rad/s: the extra turn away from a side wall nearer than ``avoid_distance``
    SIDE_STEER = 1.5
    #: rad: an escape turn after a bump ends within this of its target heading
    ESCAPE_TOLERANCE = 0.05
    #: after a bump it turns away by a random angle in this range (radians, either way)
    ESCAPE_TURN = (0.6 * math.pi, 1.4 * math.pi)

    def __init__(self, speed: float = 0.08, sense_range: float = 0.1, avoid_distance: float = 0.05,
                 turn_noise: float = 1.0) -> None:
        super().__init__(speed)
        self.sense_range = in_range("sense_range", sense_range, 0, 10, lo_open=True)
        self.avoid_distance = in_range("avoid_distance", avoid_distance, 0, 10)
        self.turn_noise = in_range("turn_noise", turn_noise, 0, 100)
        self._omega = 0.0
        self._avoiding = 0.0   # sign of the in-place turn while avoiding, 0 when not
        self._escape: float | None = None
        self._escape_pending: float | None = None

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self._omega = 0.0
        self._avoiding = 0.0
        self._escape = None
        self._escape_pending = None

    def notify_collision(self, other: str) -> None:
        self._escape_pending = float(self.rng.uniform(*self.ESCAPE_TURN)) * float(self.rng.choice([-1, 1]))

    def rim_rays(self, pose: Pose) -> tuple[np.ndarray, float] | None:
        return self._OFFSETS, self.sense_range

    def command_from_rays(self, pose: Pose, distances: Sequence[float] | None, time: float) -> MotorCommand:
        assert distances is not None  # it always asks for its rays
        if self._escape_pending is not None:
            self._escape = _wrap(pose.heading + self._escape_pending)
            self._escape_pending = None
        sense, avoid = self.sense_range, self.avoid_distance
        # nothing within range reads as the range itself
        d = [v if math.isfinite(v) else sense for v in distances]
        blocked = any(d[i] < avoid for i in self._FRONT)
        if self._escape is not None:
            err = _wrap(self._escape - pose.heading)
            if abs(err) >= self.ESCAPE_TOLERANCE:
                return self._spin(err / self.dt)
            self._escape = None
        if blocked:
            if self._avoiding == 0.0:
                left_room, right_room = sum(d[4:]), sum(d[:3])
                self._avoiding = 1.0 if left_room >= right_room else -1.0
            return self._spin(self._avoiding * 2.0 * self.speed / self.wheel_distance)
        self._avoiding = 0.0
        # Ornstein-Uhlenbeck turn rate: seeded, mean-reverting, so paths curve but do not spin
        rate = self.TURN_REVERSION
        self._omega += -rate * self._omega * self.dt + self.turn_noise * math.sqrt(2 * rate * self.dt) * float(
            self.rng.normal())
        # keep off the side walls: steer away from a side closer than the avoid distance
        side = 0.0
        if d[self._RIGHT] < avoid:
            side += self.SIDE_STEER
        if d[self._LEFT] < avoid:
            side -= self.SIDE_STEER
        return self._drive(self.speed, self._omega + side)


def make_motion(cls: type, name: str) -> Callable[..., Motion]:
    """A registered factory for ``cls`` that checks parameter names and values."""

    def factory(**params: Any) -> Motion:
        return build(cls, "motion", name, params)

    factory.__doc__ = cls.__doc__
    return factory
