"""The paper's four primitive behaviors: Go Straight, Turn Left, Turn Right, Follow Light.

Each is a :class:`~bayesarb.interfaces.Behavior`: ``command(readings, max_speed)`` gives
the two wheel speeds. The class attributes ``preconditions``, ``add`` and ``delete`` are
defaults after the paper's Figure 1(b); a behavior network file may override them.

Turns rotate in place by default (``forward=0``): the robot swings its sensors off the
obstacle without driving into it, and Go Straight then carries it past — the pair gets
it around a static obstacle. ``forward > 0`` makes a turn an arc instead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand

from ._params import in_range
from .sensors import SENSOR_SIN, light_bearing

__all__ = ["GoStraight", "TurnLeft", "TurnRight", "FollowLight", "Reactive"]



def _clip(v: float, limit: float) -> float:
    return float(min(limit, max(-limit, v)))


class GoStraight(Behavior):
    """Both wheels at ``speed * max_speed`` (default full speed)."""

    name = "go_straight"
    preconditions = ("nothing",)
    add = ("avoid_obstacle", "near_light", "reach_goal")
    delete = ()

    def __init__(self, speed: float = 1.0) -> None:
        self.speed = in_range("speed", speed, -1, 1)

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        v = _clip(self.speed * max_speed, max_speed)
        return MotorCommand(v, v)


class _Turn(Behavior):
    direction = 1.0  # +1 counter-clockwise (left)
    preconditions = ("near_obstacle", "shade_area")
    add = ("avoid_obstacle", "nothing")
    delete = ("near_obstacle",)

    def __init__(self, spin: float = 0.5, forward: float = 0.0) -> None:
        self.spin = in_range("spin", spin, 0, 1)
        self.forward = in_range("forward", forward, -1, 1)

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        f, s = self.forward * max_speed, self.direction * self.spin * max_speed
        return MotorCommand(_clip(f - s, max_speed), _clip(f + s, max_speed))


class TurnLeft(_Turn):
    """Rotate counter-clockwise: wheels ``(forward - spin, forward + spin) * max_speed``."""

    name = "turn_left"
    direction = 1.0


class TurnRight(_Turn):
    """Rotate clockwise: wheels ``(forward + spin, forward - spin) * max_speed``."""

    name = "turn_right"
    direction = -1.0


class FollowLight(Behavior):
    """Steer toward the light.

    The bearing of the light is the circular mean of the eight sensor directions
    weighted by how much each reading exceeds the dimmest one (so uniform noise and
    ambient level cancel); if every reading is equal it drives straight. Turn rate grows
    with the bearing (``gain``), forward speed with its cosine, so a light behind the
    robot makes it rotate in place first.
    """

    name = "follow_light"
    preconditions = ("near_light",)
    add = ("reach_goal",)
    delete = ()

    def __init__(self, gain: float = 1.0, speed: float = 1.0) -> None:
        self.gain = in_range("gain", gain, 0, 1e3)
        self.speed = in_range("speed", speed, -1, 1)

    def bearing(self, light: np.ndarray) -> float:
        """Bearing of the light in radians from the heading (0 = straight ahead)."""
        return light_bearing(light)

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        light = readings.get("light")
        if light is None:
            v = self.speed * max_speed
            return MotorCommand(_clip(v, max_speed), _clip(v, max_speed))
        a = self.bearing(light)
        forward = self.speed * max_speed * max(0.0, math.cos(a))
        turn = max_speed * max(-1.0, min(1.0, self.gain * a / (np.pi / 2)))
        left, right = forward - turn, forward + turn
        scale = max(1.0, abs(left) / max_speed, abs(right) / max_speed)
        return MotorCommand(left / scale, right / scale)


class Reactive(Behavior):
    """Braitenberg avoidance plus light following: a whole controller, no networks.

    Every IR reading pushes the robot away from its side: with proximities
    ``x_i = ir_i / 1023`` at directions ``θ_i``, the avoidance turn is
    ``-avoid_gain · Σ x_i sin θ_i`` (an obstacle on the left turns it right) and the
    forward speed drops by ``brake`` times the largest proximity of the four front
    sensors. The light pulls as :class:`FollowLight` steers, weakened by that same front
    proximity so that avoidance wins near an obstacle. An obstacle dead ahead balances
    the push of both sides (the potential field's saddle); then the robot turns toward
    ``side`` (``-1`` right, ``+1`` left) at ``avoid_gain`` times the front proximity.
    """

    name = "reactive"
    preconditions = ()
    add = ("avoid_obstacle", "reach_goal")
    delete = ()

    #: below this share of the front proximity, the sides' push counts as balanced
    BALANCED = 0.1

    def __init__(self, avoid_gain: float = 2.0, brake: float = 1.0, gain: float = 1.0, speed: float = 1.0,
                 side: float = -1.0) -> None:
        self.avoid_gain = float(avoid_gain)
        self.brake = float(brake)
        self.speed = float(speed)
        self.side = float(side)
        self._light = FollowLight(gain=gain, speed=speed)

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        x = np.asarray(readings["ir"], dtype=float) / 1023.0
        push = float(np.dot(x, SENSOR_SIN))
        front = float(x[1:5].max())
        turn = -self.avoid_gain * push
        if front > 0.0 and abs(push) < self.BALANCED * front:
            turn += self.side * self.avoid_gain * front
        light = readings.get("light")
        a = self._light.bearing(light) if light is not None else 0.0
        pull = max(-1.0, min(1.0, self._light.gain * a / (np.pi / 2))) * (1.0 - min(1.0, front))
        forward = self.speed * max(0.0, math.cos(a)) * max(0.0, 1.0 - self.brake * front)
        left = (forward - turn - pull) * max_speed
        right = (forward + turn + pull) * max_speed
        scale = max(1.0, abs(left) / max_speed, abs(right) / max_speed)
        return MotorCommand(left / scale, right / scale)
