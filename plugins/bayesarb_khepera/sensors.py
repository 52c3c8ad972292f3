"""The Khepera II sensors: eight IR proximity sensors and eight ambient light sensors.

Placement (DESIGN §6): sensor 0 on the left, sweeping through the front to the right,
6 and 7 at the rear, on the body's edge, pointing :data:`SENSOR_ANGLES_DEG` from the
heading. Both sensors read the *controlled* robot (``world.robot_pose``); they sit on a
body of the world's ``robot_radius`` when the world tells it
(:class:`~bayesarb.interfaces.RobotBody`), else on the Khepera II's.

Noise: each value gets ``uniform(-1, 1) * noise * full_scale`` (or a Gaussian with
standard deviation ``noise * full_scale / 2`` clipped to the same bound), then the reading
is clipped to ``[0, full_scale]``. The generator is the one passed to ``read``, so a
seeded run is reproducible.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from bayesarb.errors import InputError, PluginError
from bayesarb.interfaces import ConeSensing, LightField, RobotBody, Sensor, World, missing_capabilities

from bayesarb.limits import limit

from ._params import build, in_range

__all__ = [
    "SENSOR_ANGLES_DEG",
    "SENSOR_AXES",
    "SENSOR_COS",
    "SENSOR_SIN",
    "IR_TABLE_MM",
    "IR_TABLE_VALUES",
    "IR_RANGE",
    "FULL_SCALE",
    "KHEPERA_RADIUS",
    "ir_response",
    "IRSensor",
    "LightSensor",
    "sensor_frames",
    "light_bearing",
    "make_ir",
    "make_light",
]

SENSOR_ANGLES_DEG = (90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 160.0, -160.0)
"""Where each sensor points, in degrees from the heading (counter-clockwise positive)."""

FULL_SCALE = 1023.0
KHEPERA_RADIUS = 0.035
"""Metres: the Khepera II is a disc 70 mm across; its sensors sit on the rim."""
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


SENSOR_AXES = np.radians(SENSOR_ANGLES_DEG)
"""The sensors' axes in radians from the heading, by index; :data:`SENSOR_COS` and
:data:`SENSOR_SIN` are their cosines and sines. Every module that needs the sensors'
trigonometry takes it from here (read-only arrays)."""
SENSOR_COS, SENSOR_SIN = np.cos(SENSOR_AXES), np.sin(SENSOR_AXES)
for _a in (SENSOR_AXES, SENSOR_COS, SENSOR_SIN):
    _a.setflags(write=False)
# the same as plain floats, for the loops over eight values on the world's hot path
_SENSOR_RAD, _SENSOR_SIN, _SENSOR_COS = SENSOR_AXES.tolist(), SENSOR_SIN.tolist(), SENSOR_COS.tolist()


def light_bearing(light: np.ndarray) -> float:
    """Bearing of the light in radians from the heading (0 = straight ahead), from the
    eight light readings: the circular mean of the sensor directions weighted by how much
    each reading exceeds the dimmest one (uniform noise and ambient level cancel); 0 when
    every reading is equal."""
    # eight values: plain floats beat numpy calls (the sums run in index order, as
    # numpy's dot does for so few)
    values = np.asarray(light, dtype=float).tolist()
    if len(values) != 8:
        raise ValueError(f"light_bearing needs the eight light readings, got {len(values)}")
    low = min(values)
    s = c = total = 0.0
    for v, sin, cos in zip(values, _SENSOR_SIN, _SENSOR_COS):
        w = v - low
        total += w
        s += w * sin
        c += w * cos
    if total <= 0.0:
        return 0.0
    return float(np.arctan2(s, c))


def _body_radius(world: World, given: float | None) -> float:
    if given is not None:
        return float(given)
    return float(world.robot_radius) if isinstance(world, RobotBody) else KHEPERA_RADIUS


def _rim_points(world: World, radius: float, angles_on_body: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(n, 2)`` on the robot's rim at ``angles_on_body`` from its heading, and
    those directions as world angles ``(n,)``."""
    pose = world.robot_pose
    angles = [pose.heading + a for a in angles_on_body]
    cos, sin = math.cos, math.sin
    return np.array([(pose.x + radius * cos(a), pose.y + radius * sin(a)) for a in angles]), np.array(angles)


def sensor_frames(world: World, radius: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World positions ``(8, 2)`` and facing angles ``(8,)`` of the eight sensors."""
    return _rim_points(world, _body_radius(world, radius), _SENSOR_RAD)


class _NoisySensor(Sensor):
    size = 8
    full_scale = FULL_SCALE
    directions_deg = SENSOR_ANGLES_DEG

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", body_radius: float | None = None) -> None:
        if not 0.0 <= float(noise) <= 1.0:
            raise ValueError(f"noise must be a fraction of full scale in [0, 1], got {noise!r}")
        if noise_model not in ("uniform", "gaussian"):
            raise ValueError(f"noise_model must be 'uniform' or 'gaussian', got {noise_model!r}")
        self.noise = float(noise)
        self.noise_model = noise_model
        self.body_radius = None if body_radius is None else in_range("body_radius", body_radius, 0, 1, lo_open=True)
        self._world: World | None = None  # the world _radius was worked out for
        self._radius = KHEPERA_RADIUS

    def _radius_on(self, world: World) -> float:
        """Where the sensors sit on ``world``'s robot, worked out (and the world's
        capabilities checked) once per world."""
        if world is not self._world:
            missing = missing_capabilities(world, self.requires)
            if missing:
                raise PluginError(f"sensor '{self.name}' needs a world with {', '.join(missing)}; "
                                  f"{type(world).__name__} has not")
            self._world, self._radius = world, _body_radius(world, self.body_radius)
        return self._radius

    def _add_noise(self, values: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        bound = self.noise * self.full_scale
        if bound > 0.0:
            if self.noise_model == "uniform":
                values = values + rng.uniform(-bound, bound, size=values.shape)
            else:
                values = values + np.minimum(np.maximum(rng.normal(0.0, bound / 2.0, size=values.shape), -bound), bound)
        return np.minimum(np.maximum(values, 0.0), self.full_scale)


class IRSensor(_NoisySensor):
    """Eight IR proximity sensors, 0..1023 (larger = nearer), range 50 mm.

    Each sensor casts ``rays`` rays spread over its ``±aperture_deg`` cone (at the
    centres of equal sub-sectors), all eight sensors' rays in one ``ray_distances``
    call; the sensor reports the largest response, i.e. the nearest hit.

    With ``cone=True`` each sensor instead covers a whole sector: the bearings within
    ``±aperture_deg`` of its direction, seen from the robot's centre, out to
    :data:`IR_RANGE` beyond the rim; it reads the gap between the rim and the nearest
    point of anything there (the world's ``cone_distances``,
    :class:`~bayesarb.interfaces.ConeSensing`; ``rays`` is then unused). A wall's end
    or a wall met at a shallow angle is then seen as surely as a cylinder: rays can pass
    beside a thin end, meet a grazed wall only far along, and a cone with its apex on the
    rim leaves a blind strip along the rim between two sensors. With
    ``aperture_deg >= 22.5`` the six front sectors leave no gap from -112.5° to 112.5°,
    so anything within range at those bearings is read at its true gap
    (``docs/robot-kit.md``; the paper's reproduction keeps the default two rays in ±15°).

    Args:
        noise: noise bound as a fraction of full scale (default 5%, as in the paper).
        noise_model: ``"uniform"`` (default) or ``"gaussian"`` (clipped to the bound).
        rays: rays per sensor (default 2, so 16 rays in all).
        aperture_deg: half-angle of each sensor's cone (default 15°).
        body_radius: where the sensors sit; default the world's robot radius.
        cone: read the nearest point in each sensor's whole sector instead of casting rays.
    """

    name = "ir"
    range_m = IR_RANGE

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", rays: int = 2,
                 aperture_deg: float = 15.0, body_radius: float | None = None, cone: bool = False) -> None:
        super().__init__(noise, noise_model, body_radius)
        self.cone = bool(cone)
        if self.cone:
            self.requires = (ConeSensing,)
            if float(aperture_deg) > 90.0:
                raise InputError(f"a cone's half-angle is at most 90 degrees, got {aperture_deg!r}",
                                 key_path=["aperture_deg"])
        in_range("rays", rays, 1)
        limit("rays per sensor").check(int(rays), what="rays", key_path=["rays"])
        self.rays = int(rays)
        a = math.radians(in_range("aperture_deg", aperture_deg, 0, 180))
        k = np.arange(self.rays)
        offsets = -a + (2 * k + 1) * a / self.rays  # centres of equal sub-sectors
        self._ray_sensor_angle = np.repeat(_SENSOR_RAD, self.rays).tolist()  # each ray's sensor,
        self._ray_offset = np.tile(offsets, 8)                              # its angle off the sensor's axis
        self._half_angle = a

    def rays_of(self, world: World) -> tuple[np.ndarray, np.ndarray]:
        """Origins ``(8 * rays, 2)`` and world angles of every ray, sensor by sensor."""
        origins, sensor_angles = _rim_points(world, self._radius_on(world), self._ray_sensor_angle)
        return origins, sensor_angles + self._ray_offset

    def distances(self, world: World) -> np.ndarray:
        """Nearest hit per sensor (``inf`` = none within range), metres, shape ``(8,)``."""
        if self.cone:
            radius = self._radius_on(world)  # which checks that the world is ConeSensing
            _, angles = _rim_points(world, 0.0, _SENSOR_RAD)
            pose = world.robot_pose
            cones = cast(ConeSensing, world)
            d = np.asarray(cones.cone_distances(np.array([[pose.x, pose.y]]).repeat(8, axis=0), angles,
                                                self._half_angle, radius + IR_RANGE, exclude="robot"), dtype=float)
            return np.maximum(d - radius, 0.0)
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
    requires = (LightField,)

    def __init__(self, noise: float = 0.05, noise_model: str = "uniform", gain: float = 1.0,
                 body_radius: float | None = None) -> None:
        super().__init__(noise, noise_model, body_radius)
        self.gain = in_range("gain", gain, 0, 1e6)

    def noiseless(self, world: World) -> np.ndarray:
        pos, ang = _rim_points(world, self._radius_on(world), _SENSOR_RAD)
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
