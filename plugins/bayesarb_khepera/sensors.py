"""The Khepera II sensors: eight IR proximity sensors and eight ambient light sensors.

Placement (DESIGN §6): sensor 0 on the left, sweeping through the front to the right,
6 and 7 at the rear, on the body's edge, pointing :data:`SENSOR_ANGLES_DEG` from the
heading. Both sensors read the *controlled* robot (``world.robot_pose``).

Noise: each value gets ``uniform(-1, 1) * noise * full_scale`` (or a Gaussian with
standard deviation ``noise * full_scale / 2`` clipped to the same bound), then the reading
is clipped to ``[0, full_scale]``. The generator is the one passed to ``read``, so a
seeded run is reproducible.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bayesarb.interfaces import Sensor, World

from bayesarb.limits import limit

from ._params import build, in_range

__all__ = [
    "SENSOR_ANGLES_DEG",
    "IR_TABLE_MM",
    "IR_TABLE_VALUES",
    "IR_RANGE",
    "FULL_SCALE",
    "ir_response",
    "IRSensor",
    "LightSensor",
    "sensor_frames",
    "make_ir",
    "make_light",
]

SENSOR_ANGLES_DEG = (90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 160.0, -160.0)
"""Where each sensor points, in degrees from the heading (counter-clockwise positive)."""

FULL_SCALE = 1023.0
IR_RANGE = 0.05
"""Metres: the IR response is 0 at and beyond this distance from the sensor."""

# Shaped like the Khepera II proximity curve (K-Team manual, white paper target):
# saturated at contact, steep fall over the first 3 cm, a tail to 5 cm.
IR_TABLE_MM = np.array([0.0, 2.5, 5.0, 7.5, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0])
IR_TABLE_VALUES = np.array([1023.0, 1010.0, 980.0, 920.0, 840.0, 640.0, 440.0, 280.0, 170.0, 95.0, 45.0, 15.0, 0.0])


def ir_response(distance: np.ndarray | float) -> np.ndarray:
    """Noiseless IR value for an obstacle at ``distance`` metres (``inf`` = nothing): 1023 at
    contact, strictly decreasing, 0 from :data:`IR_RANGE` on (linear interpolation)."""
    d_mm = np.asarray(distance, dtype=float) * 1000.0
    return np.interp(d_mm, IR_TABLE_MM, IR_TABLE_VALUES, left=IR_TABLE_VALUES[0], right=0.0)


_SENSOR_RAD = np.radians(SENSOR_ANGLES_DEG)
_SENSOR_RAD_L = _SENSOR_RAD.tolist()
_SENSOR_RAD_L = _SENSOR_RAD.tolist()


def _body_radius(world: World, given: float | None) -> float:
    if given is not None:
        return float(given)
    r = getattr(world, "robot_radius", None)
    if r is not None:
        return float(r)
    scenario = getattr(world, "scenario", None)
    if scenario is not None:
        return float(scenario.robot.diameter) / 2.0
    return 0.035


def sensor_frames(world: World, radius: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World positions ``(8, 2)`` and facing angles ``(8,)`` of the eight sensors."""
    pose = world.robot_pose
    r = _body_radius(world, radius)
    h, x, y = pose.heading, pose.x, pose.y
    ang = [h + a for a in _SENSOR_RAD_L]  # eight values: Python floats, the same as numpy's
    cos, sin = math.cos, math.sin
    return np.array([(x + r * cos(a), y + r * sin(a)) for a in ang]), np.array(ang)


class _NoisySensor(Sensor):
    size = 8
    full_scale = FULL_SCALE

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", body_radius: float | None = None) -> None:
        if not 0.0 <= float(noise) <= 1.0:
            raise ValueError(f"noise must be a fraction of full scale in [0, 1], got {noise!r}")
        if noise_model not in ("uniform", "gaussian"):
            raise ValueError(f"noise_model must be 'uniform' or 'gaussian', got {noise_model!r}")
        self.noise = float(noise)
        self.noise_model = noise_model
        self.body_radius = None if body_radius is None else in_range("body_radius", body_radius, 0, 1, lo_open=True)

    def _add_noise(self, values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        bound = self.noise * self.full_scale
        if bound > 0.0:
            if self.noise_model == "uniform":
                values = values + rng.uniform(-bound, bound, size=values.shape)
            else:
                values = values + np.minimum(np.maximum(rng.normal(0.0, bound / 2.0, size=values.shape), -bound), bound)
        # np.minimum/np.maximum: np.clip costs several microseconds on 8 values
        return np.minimum(np.maximum(values, 0.0), self.full_scale)


class IRSensor(_NoisySensor):
    """Eight IR proximity sensors, 0..1023 (larger = nearer), range 50 mm.

    Each sensor casts ``rays`` rays spread over its ``±aperture_deg`` cone (at the
    centres of equal sub-sectors) in one vectorized ``ray_distances`` call; the sensor
    reports the largest response, i.e. the nearest hit.

    Args:
        noise: noise bound as a fraction of full scale (default 5%, as in the paper).
        noise_model: ``"uniform"`` (default) or ``"gaussian"`` (clipped to the bound).
        rays: rays per sensor (default 2, so 16 rays in all).
        aperture_deg: half-angle of each sensor's cone (default 15°).
        body_radius: where the sensors sit; default the world's robot radius.
    """

    name = "ir"

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", rays: int = 2,
                 aperture_deg: float = 15.0, body_radius: float | None = None) -> None:
        super().__init__(noise, noise_model, body_radius)
        in_range("rays", rays, 1)
        limit("rays per sensor").check(int(rays), what="rays", key_path=["rays"])
        self.rays = int(rays)
        a = math.radians(in_range("aperture_deg", aperture_deg, 0, 180))
        k = np.arange(self.rays)
        self._offsets = -a + (2 * k + 1) * a / self.rays  # centres of equal sub-sectors
        self._ray_sensor_angle = np.repeat(_SENSOR_RAD, self.rays)       # (8 * rays,)
        self._ray_offset = np.tile(self._offsets, 8)
        self._ray_sensor_angle_l = self._ray_sensor_angle.tolist()
        self._ray_offset_l = self._ray_offset.tolist()

    def rays_of(self, world: World) -> tuple[np.ndarray, np.ndarray]:
        """Origins ``(8 * rays, 2)`` and world angles of every ray, sensor by sensor."""
        pose = world.robot_pose
        r = _body_radius(world, self.body_radius)
        sa = pose.heading + self._ray_sensor_angle
        origins = np.empty((len(sa), 2))
        origins[:, 0] = pose.x + r * np.cos(sa)
        origins[:, 1] = pose.y + r * np.sin(sa)
        return origins, sa + self._ray_offset

    def distances(self, world: World) -> np.ndarray:
        """Nearest hit per sensor (``inf`` = none within range), metres, shape ``(8,)``."""
        fast = getattr(world, "ray_distances_list", None)
        if fast is not None:  # the kinematic world: 16 rays as Python floats, the same floats
            pose = world.robot_pose
            r = _body_radius(world, self.body_radius)
            h, x, y = pose.heading, pose.x, pose.y
            cos, sin = math.cos, math.sin
            sa = [h + a for a in self._ray_sensor_angle_l]
            d = fast([x + r * cos(a) for a in sa], [y + r * sin(a) for a in sa],
                     [a + o for a, o in zip(sa, self._ray_offset_l)], IR_RANGE, exclude="robot")
            k = self.rays
            return np.array([min(d[i * k:(i + 1) * k]) for i in range(8)])
        origins, angles = self.rays_of(world)
        d = np.asarray(world.ray_distances(origins, angles, IR_RANGE, exclude="robot"), dtype=float)
        return d.reshape(8, self.rays).min(axis=1)

    def noiseless(self, world: World) -> np.ndarray:
        return ir_response(self.distances(world))

    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        return self._add_noise(self.noiseless(world), rng)


class LightSensor(_NoisySensor):
    """Eight ambient light sensors with the IR placement, 0..1023, **larger = brighter**.

    (The real Khepera reports darker as larger; this kit inverts it so that both sensors
    read "more" as "more of what they sense".) The value is
    ``1023 * clip(gain * world.light_intensity(...), 0, 1)`` plus noise.
    """

    name = "light"

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", gain: float = 1.0,
                 body_radius: float | None = None) -> None:
        super().__init__(noise, noise_model, body_radius)
        self.gain = in_range("gain", gain, 0, 1e6)

    def noiseless(self, world: World) -> np.ndarray:
        fast = getattr(world, "light_intensity_list", None)
        if fast is not None:  # the kinematic world: eight values as Python floats, the same floats
            pose = world.robot_pose
            r = _body_radius(world, self.body_radius)
            h, x, y = pose.heading, pose.x, pose.y
            cos, sin = math.cos, math.sin
            ang = [h + a for a in _SENSOR_RAD_L]
            cs, sn = [cos(a) for a in ang], [sin(a) for a in ang]
            fs, gain = self.full_scale, self.gain
            out = []
            # each sensor faces the way it sits: the same cosines and sines serve both
            for v in fast([x + r * c for c in cs], [y + r * s for s in sn], ang, cosines=cs, sines=sn):
                v = gain * v  # full_scale * np.minimum(np.maximum(gain * v, 0), 1), element by element
                v = v if v >= 0.0 else 0.0
                out.append(fs * (v if v <= 1.0 else 1.0))
            return np.array(out)
        pos, ang = sensor_frames(world, self.body_radius)
        light = np.asarray(world.light_intensity(pos, ang), dtype=float)
        return self.full_scale * np.minimum(np.maximum(self.gain * light, 0.0), 1.0)

    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        return self._add_noise(self.noiseless(world), rng)


def make_ir(noise: float = 0.05, **params: Any) -> IRSensor:
    """The registered ``ir`` factory: checks parameter names and values."""
    return build(IRSensor, "sensor", "ir", {"noise": noise, **params})


def make_light(noise: float = 0.05, **params: Any) -> LightSensor:
    """The registered ``light`` factory: checks parameter names and values."""
    return build(LightSensor, "sensor", "light", {"noise": noise, **params})
