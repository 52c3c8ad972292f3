"""How moving obstacles drive: ``wander``, ``waypoints``, ``straight`` and ``still``.

Each is a :class:`~bayesarb.interfaces.Motion` built as ``factory(speed=..., **params)``.
Worlds that know more call ``bind(name=, radius=, wheel_distance=, dt=)`` before
``reset(rng)`` (the kinematic world does); without it the Khepera defaults apply.
A world may also call ``notify_collision(other)`` after the obstacle bumped into
something; the motions use it to turn away.

Sensing motions (``wander``, ``straight``) cast rays with ``include_robots=False`` when
the world supports that keyword: they see walls and cylinders but not robots, so they
can run into the controlled robot, as in the paper's experiment.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from bayesarb.interfaces import Motion, MotorCommand, Pose, World

from ._params import build, in_range

__all__ = ["Wander", "Waypoints", "Straight", "Still", "make_motion"]


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class _Driving(Motion):
    def __init__(self, speed: float = 0.08) -> None:
        if not float(speed) >= 0.0:
            raise ValueError(f"speed must be >= 0, got {speed!r}")
        self.speed = float(speed)
        self.body = ""
        self.radius = 0.035
        self.wheel_distance = 0.053
        self.dt = 0.1
        self.rng = np.random.default_rng(0)

    def bind(self, name: str, radius: float, wheel_distance: float, dt: float) -> None:
        self.body, self.radius, self.wheel_distance, self.dt = name, float(radius), float(wheel_distance), float(dt)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def notify_collision(self, other: str) -> None:
        """The world reports a bump; by default nothing changes."""

    def _rays_list(self, world: World, pose: Pose, offsets: list[float], max_range: float) -> list[float]:
        """:meth:`_rays` as a list, through the world's ``ray_distances_list`` when it has
        one (the kinematic world: no array conversions for a few rays)."""
        fast = getattr(world, "ray_distances_list", None)
        if fast is None:
            return self._rays(world, pose, np.asarray(offsets, dtype=float), max_range).tolist()
        h, x, y, r = pose.heading, pose.x, pose.y, self.radius
        ang = [h + o for o in offsets]
        cs = [math.cos(a) for a in ang]
        sn = [math.sin(a) for a in ang]
        # the rays point the way their origins sit: the same cosines and sines serve both
        return fast([x + r * c for c in cs], [y + r * s for s in sn], ang, max_range,
                    exclude=self.body or "robot", include_robots=False, cosines=cs, sines=sn)

    def _rays(self, world: World, pose: Pose, offsets: np.ndarray, max_range: float) -> np.ndarray:
        # a few rays: the origins on Python floats (the same floats as numpy's)
        h, x, y, r = pose.heading, pose.x, pose.y, self.radius
        ang = [h + o for o in offsets.tolist()]
        cos, sin = math.cos, math.sin
        origins = np.array([(x + r * cos(a), y + r * sin(a)) for a in ang])
        try:
            return np.asarray(world.ray_distances(origins, ang, max_range, exclude=self.body or "robot",
                                                  include_robots=False), dtype=float)
        except TypeError:  # a world without the include_robots keyword
            return np.asarray(world.ray_distances(origins, ang, max_range, exclude=self.body or "robot"), dtype=float)

    def _spin(self, rate: float) -> MotorCommand:
        """Rotate in place at ``rate`` rad/s, limited to what the wheels allow at ``speed``."""
        w_max = 2.0 * self.speed / self.wheel_distance
        w = max(-w_max, min(w_max, rate))
        s = w * self.wheel_distance / 2.0
        return MotorCommand(-s, s)

    def _drive(self, v: float, omega: float) -> MotorCommand:
        s = omega * self.wheel_distance / 2.0
        left, right = v - s, v + s
        scale = max(1.0, abs(left) / max(self.speed, 1e-12), abs(right) / max(self.speed, 1e-12))
        return MotorCommand(left / scale, right / scale)


class Still(Motion):
    """Stands where it started (a parked robot)."""

    name = "still"

    def __init__(self, speed: float = 0.0) -> None:
        self.speed = float(speed)

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class Straight(_Driving):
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

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        bumped, self._bumped = self._bumped, False
        if self._target is None:
            near = self._rays(world, pose, self._OFFSETS, self.turn_distance)
            if bumped or bool(np.any(np.isfinite(near))):
                self._target = _wrap(pose.heading + math.pi)
        if self._target is not None:
            err = _wrap(self._target - pose.heading)
            if abs(err) < 1e-3:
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
        if abs(err) > 0.5:
            return self._spin(err / self.dt)
        v = min(self.speed, dist / self.dt)
        return self._drive(v, err / self.dt)


class Wander(_Driving):
    """Wanders at ``speed``, avoiding walls and static cylinders; blind to robots.

    Seven rays (−90°…90°) reach ``sense_range`` from the body's edge. When one of the
    forward rays (±45°) sees something within ``avoid_distance`` it rotates in place
    toward the more open side until the way is clear; otherwise it drives forward on a
    seeded random course: its turn rate follows a mean-reverting random walk with
    standard deviation ``turn_noise`` rad/s. After a bump (for example into another
    robot, which it cannot see) it turns away by a random angle.
    """

    name = "wander"
    _OFFSETS = np.radians([-90.0, -45.0, -20.0, 0.0, 20.0, 45.0, 90.0])
    _FRONT = np.array([1, 2, 3, 4, 5])
    _FRONT_L = (1, 2, 3, 4, 5)
    _OFFSETS_L = _OFFSETS.tolist()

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
        self._escape_pending = float(self.rng.uniform(0.6 * math.pi, 1.4 * math.pi)) * float(self.rng.choice([-1, 1]))

    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        if self._escape_pending is not None:
            self._escape = _wrap(pose.heading + self._escape_pending)
            self._escape_pending = None
        sense, avoid = self.sense_range, self.avoid_distance
        d = [v if math.isfinite(v) else sense for v in self._rays_list(world, pose, self._OFFSETS_L, sense)]
        blocked = any(d[i] < avoid for i in self._FRONT_L)
        if self._escape is not None:
            err = _wrap(self._escape - pose.heading)
            if abs(err) < 0.05 and not blocked:
                self._escape = None
            elif abs(err) >= 0.05:
                return self._spin(err / self.dt)
            else:
                self._escape = None
        if blocked:
            if self._avoiding == 0.0:
                left_room, right_room = sum(d[4:]), sum(d[:3])  # in order, as numpy sums a few values
                self._avoiding = 1.0 if left_room >= right_room else -1.0
            return self._spin(self._avoiding * 2.0 * self.speed / self.wheel_distance)
        self._avoiding = 0.0
        # Ornstein-Uhlenbeck turn rate: seeded, mean-reverting, so paths curve but do not spin
        theta = 1.0
        self._omega += -theta * self._omega * self.dt + self.turn_noise * math.sqrt(2 * theta * self.dt) * float(
            self.rng.normal())
        # keep off the side walls: steer away from a side closer than the avoid distance
        side = 0.0
        if d[0] < self.avoid_distance:
            side += 1.5
        if d[6] < self.avoid_distance:
            side -= 1.5
        return self._drive(self.speed, self._omega + side)


def make_motion(cls: type, name: str):  # type: ignore[no-untyped-def]
    """A registered factory for ``cls`` that checks parameter names and values."""

    def factory(**params: Any) -> Motion:
        return build(cls, "motion", name, params)

    factory.__doc__ = cls.__doc__
    return factory
