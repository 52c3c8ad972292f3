"""The ``bumper`` sensor: two switches at the front of the body, left and right."""

from __future__ import annotations

from typing import Any

import numpy as np

from bayesarb.interfaces import RobotBody, Sensor, World

__all__ = ["BumperSensor", "DEFAULT_BODY_RADIUS"]

#: m: where the switches sit on a world that does not tell its robot's radius (the
#: Khepera II's body, the robot this example's scenarios drive)
DEFAULT_BODY_RADIUS = 0.035


class BumperSensor(Sensor):
    """Two front bumpers at ``±angle_deg`` from the heading.

    A bumper reads 1 when a body lies within ``reach`` metres of the robot's skin along
    its direction (a whisker-like bumper: it closes just before the bodies touch, since
    a touch already ends an episode), else 0. ``noise`` is accepted for the sensor
    interface and ignored: a switch does not drift.
    """

    name = "bumper"
    size = 2
    full_scale = 1.0

    def __init__(self, noise: float = 0.0, reach: float = 0.015, angle_deg: float = 30.0,
                 body_radius: float | None = None, **_: Any) -> None:
        if reach <= 0:
            raise ValueError(f"bumper reach must be positive, got {reach}")
        self.noise = float(noise)
        self.reach = float(reach)
        self.angle = float(np.radians(angle_deg))
        self.body_radius = body_radius

    def _radius(self, world: World) -> float:
        """Where the switches sit: ``body_radius`` when given, else the rim of the world's
        robot (a world that tells its robot's radius is a :class:`RobotBody`), else
        :data:`DEFAULT_BODY_RADIUS`."""
        if self.body_radius is not None:
            return float(self.body_radius)
        if isinstance(world, RobotBody):
            return float(world.robot_radius)
        return DEFAULT_BODY_RADIUS

    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        pose = world.robot_pose
        r = self._radius(world)
        angles = pose.heading + np.array([self.angle, -self.angle])  # left, right
        origins = np.stack([pose.x + r * np.cos(angles), pose.y + r * np.sin(angles)], axis=1)
        dist = np.asarray(world.ray_distances(origins, angles, self.reach), dtype=float)
        return (dist <= self.reach).astype(float)
