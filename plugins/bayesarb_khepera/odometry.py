"""The ``odometry`` sensor: the robot's own pose as its wheel encoders integrate it.

A reading is ``[x, y, heading]`` (metres, metres, radians in ``[0, 2π)``) of the
controlled robot (``world.robot_pose``). The Khepera II counts wheel-encoder pulses, and
a perception that differences two readings gets the robot's own motion over the tick —
what its motor command did — which is all :mod:`bayesarb_khepera.motion_perception`
needs. Error: each value gets ``uniform(-1, 1) * noise * scale`` (``scale_m`` for the
position, default 1 cm, ``scale_rad`` for the heading, default 0.02 rad), so with the
scenario's usual 5 % noise the odometer is off by at most 0.5 mm and 0.06° per reading,
independently each tick (no drift: an episode is 40 s).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bayesarb.interfaces import Sensor, World

from ._params import build, in_range

__all__ = ["OdometrySensor", "make_odometry", "ODOMETRY_FULL_SCALE"]

#: readings lie in [0, this]: positions inside an arena, headings below 2π
ODOMETRY_FULL_SCALE = 1000.0


class OdometrySensor(Sensor):
    """The robot's pose from its wheel encoders, ``[x, y, heading]``.

    Args:
        noise: error bound as a fraction of ``scale_m`` / ``scale_rad`` (default 5%).
        scale_m: metres of position error at noise 1 (default 0.01).
        scale_rad: radians of heading error at noise 1 (default 0.02).
    """

    name = "odometry"
    size = 3
    full_scale = ODOMETRY_FULL_SCALE

    def __init__(self, noise: float = 0.05, scale_m: float = 0.01, scale_rad: float = 0.02) -> None:
        if not 0.0 <= float(noise) <= 1.0:
            raise ValueError(f"noise must be a fraction in [0, 1], got {noise!r}")
        self.noise = float(noise)
        self.scale_m = float(in_range("scale_m", scale_m, 0, 1))
        self.scale_rad = float(in_range("scale_rad", scale_rad, 0, 1))

    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        pose = world.robot_pose
        value = np.array([pose.x, pose.y, pose.heading % (2 * math.pi)], dtype=float)
        if self.noise > 0.0:
            bound = self.noise * np.array([self.scale_m, self.scale_m, self.scale_rad])
            value = value + rng.uniform(-1.0, 1.0, size=3) * bound
            value[2] %= 2 * math.pi
        return np.minimum(np.maximum(value, 0.0), ODOMETRY_FULL_SCALE)


def make_odometry(noise: float = 0.05, **params: Any) -> OdometrySensor:
    """The registered ``odometry`` factory: checks parameter names and values."""
    return build(OdometrySensor, "sensor", "odometry", {"noise": noise, **params})
