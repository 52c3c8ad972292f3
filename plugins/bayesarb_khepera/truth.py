"""The world's true situation around the robot, in the terms the paper model's
situation nodes use.

The perception infers where the nearest obstacle is and how it moves from eight noisy IR
readings; this module computes the same quantities from the world's ground truth (the
scenario's walls, the episode layout's cylinders and the observed poses), so an arm can
bias the behavior network with the *true* situation (``oracle-bias``), a trace can record
it beside what was inferred (``bayesarb run --truth``), and a learner can use it as a
label.

API
---
:func:`situation` ``(scenario, layout, now, before=None, dt=None) -> Situation``
    The pure function: the nearest moving and the nearest static body at observation
    ``now``. Velocities are the true motion over the last control step (``before`` to
    ``now``, ``dt`` seconds; default the scenario's control step); without ``before``
    every body counts as still.
:class:`TruthTracker`
    The same, per tick: ``reset(layout, observation)`` at the start of an episode,
    ``update(observation)`` after every world step (it keeps the previous observation).
:func:`situation_states` ``(situation, sensing_range=IR_RANGE, lookback_s=0.3) -> dict``
    The situation as states of the paper model's nodes (``position_of_obstacles``,
    ``distance_of_obstacles``, ``left_object``, ``right_object``, ``front_object``,
    ``rear_object``): hard evidence for a Bayesian network built on
    :data:`~bayesarb_khepera.perception.EVIDENCE_NODES`.
:func:`position_sector` / :func:`side_sector`
    A bearing (degrees, 0 ahead, counter-clockwise positive) to the seven-state
    ``position_of_obstacles`` sector or to the four sides of the direction nodes.

Conventions
-----------
*distance*
    clearance in metres from the robot's body to the body's surface (what an IR sensor on
    the robot's edge measures), never negative.
*bearing*
    of the body's point nearest to the robot centre, in the robot frame, degrees in
    (-180, 180]: 0 dead ahead, +90 on the left, -90 on the right.
*range rate*
    d(distance)/dt in m/s: negative while the body and the robot close in.
*bearing rate*
    d(bearing)/dt in degrees per second, including the robot's own turning.
*motion*
    the direction the body moves *relative to the robot* (its velocity minus the
    robot's), in the robot frame, degrees; ``None`` when that relative speed is below
    :data:`STILL_SPEED`.

Sectors. Each IR sensor covers the bearings nearer to its direction
(:data:`~bayesarb_khepera.sensors.SENSOR_ANGLES_DEG`) than to any other sensor's; a
sector is the union of its sensors' bearings, grouped as the paper model groups them:
``position_of_obstacles`` by :data:`POSITION_OF_SENSOR` (0 left, 1 front_left, 2 and 3
front, 4 front_right, 5 right, 6 and 7 rear), the direction nodes by the perception's
:data:`~bayesarb_khepera.perception.SECTORS` (left 0-1, front 2-3, right 4-5, rear 6-7).

Needs numpy only; works for any world whose bodies are the scenario's (walls, cylinders
of :func:`bayesarb.scenario.sample_layout`, moving discs named in the observation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from bayesarb.interfaces import Observation, Pose
from bayesarb.scenario import Layout, Scenario

from .perception import SECTORS
from .sensors import IR_RANGE, SENSOR_ANGLES_DEG

__all__ = [
    "POSITION_OF_SENSOR",
    "SIDE_OF_SENSOR",
    "STILL_SPEED",
    "RECEDING_SPEED",
    "BodyTruth",
    "Situation",
    "TruthTracker",
    "situation",
    "situation_states",
    "position_sector",
    "side_sector",
    "nearest_sensor",
]

POSITION_OF_SENSOR: tuple[str, ...] = ("left", "front_left", "front", "front", "front_right", "right", "rear", "rear")
"""IR sensor index -> the ``position_of_obstacles`` state it stands for (the paper model's grouping)."""

SIDE_OF_SENSOR: tuple[str, ...] = tuple(
    next(side for side, pair in SECTORS.items() if i in pair) for i in range(len(SENSOR_ANGLES_DEG)))
"""IR sensor index -> the side (left, front, right, rear) the direction nodes give it."""

STILL_SPEED = 1e-4
"""m/s: a relative speed below this has no direction (:attr:`BodyTruth.motion_deg` is ``None``)."""

RECEDING_SPEED = 1e-3
"""m/s: a body goes away only when the gap grows faster than this. A gap that holds (the
robot turning on the spot in front of a wall) is no escape: the obstacle is still there
to be avoided, so :func:`situation_states` says ``approach``."""

_DEFAULT_MOVING_RADIUS = 0.035  # m: a Khepera-sized disc, for an observed body the layout does not list


def _wrap_deg(a: float) -> float:
    """An angle in degrees brought into (-180, 180]."""
    a = math.fmod(a, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a


def nearest_sensor(bearing_deg: float) -> int:
    """The IR sensor whose direction is nearest to ``bearing_deg`` (the first on a tie)."""
    gaps = [abs(_wrap_deg(bearing_deg - a)) for a in SENSOR_ANGLES_DEG]
    return gaps.index(min(gaps))


def position_sector(bearing_deg: float) -> str:
    """The ``position_of_obstacles`` state of a bearing: left, front_left, front,
    front_right, right or rear."""
    return POSITION_OF_SENSOR[nearest_sensor(bearing_deg)]


def side_sector(bearing_deg: float) -> str:
    """The side of a bearing as the direction nodes see it: left, front, right or rear."""
    return SIDE_OF_SENSOR[nearest_sensor(bearing_deg)]


@dataclass(frozen=True)
class BodyTruth:
    """One body seen from the robot (see the module docstring for the conventions)."""

    name: str
    kind: str  # "moving" or "static"
    distance: float
    bearing_deg: float
    sector: str
    side: str
    range_rate: float
    bearing_rate_deg: float
    motion_deg: float | None

    @property
    def approaching(self) -> bool:
        """Whether the gap to the robot is closing."""
        return self.range_rate < 0.0

    @property
    def receding(self) -> bool:
        """Whether the gap grows faster than :data:`RECEDING_SPEED`."""
        return self.range_rate > RECEDING_SPEED

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        for k in ("distance", "bearing_deg", "range_rate", "bearing_rate_deg", "motion_deg"):
            if d[k] is not None:
                d[k] = round(float(d[k]), 6)
        return d


@dataclass(frozen=True)
class Situation:
    """The nearest moving and the nearest static body (``None`` when there is none)."""

    time: float
    moving: BodyTruth | None
    static: BodyTruth | None

    @property
    def nearest(self) -> BodyTruth | None:
        """Whichever of the two is closer (the moving one on a tie)."""
        bodies = [b for b in (self.moving, self.static) if b is not None]
        return min(bodies, key=lambda b: b.distance) if bodies else None

    def to_json(self) -> dict[str, Any]:
        return {"time": round(float(self.time), 6),
                "moving": None if self.moving is None else self.moving.to_json(),
                "static": None if self.static is None else self.static.to_json()}


def _closest_on_segment(px: float, py: float, a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    ex, ey = b[0] - a[0], b[1] - a[1]
    L2 = ex * ex + ey * ey
    t = 0.0 if L2 <= 0.0 else min(1.0, max(0.0, ((px - a[0]) * ex + (py - a[1]) * ey) / L2))
    return a[0] + t * ex, a[1] + t * ey


def _body(name: str, kind: str, robot: Pose, v_robot: tuple[float, float], omega: float,
          cx: float, cy: float, v_body: tuple[float, float], surface: float) -> BodyTruth:
    """A body whose point nearest the robot centre is ``(cx, cy)``, moving with ``v_body``;
    ``surface`` is the robot's radius plus the body's (0 for a wall)."""
    rx, ry = cx - robot.x, cy - robot.y  # from the robot to the body
    r = math.hypot(rx, ry)
    vx, vy = v_body[0] - v_robot[0], v_body[1] - v_robot[1]  # the body's motion relative to the robot
    if r > 0.0:
        range_rate = (rx * vx + ry * vy) / r
        bearing_rate = math.degrees((rx * vy - ry * vx) / (r * r) - omega)
        bearing = _wrap_deg(math.degrees(math.atan2(ry, rx) - robot.heading))
    else:  # the robot's centre on the body: no direction to speak of
        range_rate, bearing_rate, bearing = 0.0, 0.0, 0.0
    speed = math.hypot(vx, vy)
    motion = _wrap_deg(math.degrees(math.atan2(vy, vx) - robot.heading)) if speed >= STILL_SPEED else None
    return BodyTruth(name, kind, max(0.0, r - surface), bearing, position_sector(bearing), side_sector(bearing),
                     range_rate, bearing_rate, motion)


def _velocity(now: Pose, before: Pose | None, dt: float) -> tuple[float, float]:
    if before is None or dt <= 0.0:
        return (0.0, 0.0)
    return ((now.x - before.x) / dt, (now.y - before.y) / dt)


def situation(scenario: Scenario, layout: Layout, now: Observation, before: Observation | None = None,
              dt: float | None = None) -> Situation:
    """The nearest moving and the nearest static body around the robot at ``now``.

    Static bodies are the arena's four walls (``wall:south``, ``wall:east``,
    ``wall:north``, ``wall:west``), its inner walls (``wall:inner<i>``) and the layout's
    cylinders; moving bodies are the observation's obstacles (radius from the layout).
    Velocities (range rate, bearing rate, motion) are the true displacement from
    ``before`` to ``now`` divided by ``dt``; without ``before`` every body is still.
    """
    dt = float(scenario.control_step if dt is None else dt)
    robot = now.robot
    r_robot = scenario.robot.diameter / 2.0
    prev_robot = before.robot if before is not None else None
    v_robot = _velocity(robot, prev_robot, dt)
    omega = 0.0
    if prev_robot is not None and dt > 0.0:
        omega = math.radians(_wrap_deg(math.degrees(robot.heading - prev_robot.heading))) / dt

    radii = {m.name: m.diameter / 2.0 for m in layout.moving}
    moving: BodyTruth | None = None
    for name, pose in now.obstacles.items():
        prev = before.obstacles.get(name) if before is not None else None
        body = _body(name, "moving", robot, v_robot, omega, pose.x, pose.y, _velocity(pose, prev, dt),
                     r_robot + radii.get(name, _DEFAULT_MOVING_RADIUS))
        if moving is None or body.distance < moving.distance:
            moving = body

    w, h = scenario.arena.width, scenario.arena.height
    walls: list[tuple[str, Sequence[float], Sequence[float]]] = [
        ("wall:south", (0.0, 0.0), (w, 0.0)), ("wall:east", (w, 0.0), (w, h)),
        ("wall:north", (w, h), (0.0, h)), ("wall:west", (0.0, h), (0.0, 0.0))]
    walls += [(f"wall:inner{i}", tuple(a), tuple(b)) for i, (a, b) in enumerate(scenario.arena.walls)]
    static: BodyTruth | None = None
    for name, a, b in walls:
        cx, cy = _closest_on_segment(robot.x, robot.y, a, b)
        body = _body(name, "static", robot, v_robot, omega, cx, cy, (0.0, 0.0), r_robot)
        if static is None or body.distance < static.distance:
            static = body
    for c in layout.cylinders:
        body = _body(c.name, "static", robot, v_robot, omega, c.x, c.y, (0.0, 0.0), r_robot + c.radius)
        if static is None or body.distance < static.distance:
            static = body
    return Situation(float(now.time), moving, static)


_TO_SIDE = {  # direction node -> (its own side, {side the obstacle came from: state}, default state)
    "left_object": ("left", {"front": "front2left", "rear": "rear2left"}, "left"),
    "right_object": ("right", {"front": "front2right", "rear": "rear2right"}, "right"),
    "front_object": ("front", {"left": "left2front", "right": "right2front"}, "front"),
    "rear_object": ("rear", {"left": "left2rear", "right": "right2rear"}, "rear"),
}


def situation_states(truth: Situation, sensing_range: float = IR_RANGE, lookback_s: float = 0.3) -> dict[str, str]:
    """The situation as states of the paper model's situation nodes (hard evidence).

    Only the nearest body within ``sensing_range`` metres counts (default the IR range:
    what the robot could sense at all). Then

    * ``position_of_obstacles`` = its sector (:func:`position_sector`), else ``none``;
    * ``distance_of_obstacles`` = ``go_away`` when it recedes (range rate above
      :data:`RECEDING_SPEED`), else ``approach``; left out when nothing is in range (there is no trend to speak of, as the
      perception's evidence is then uninformative too);
    * ``<side>_object`` = where it is now against where it was ``lookback_s`` seconds ago
      (the bearing moved back by its bearing rate; the perception compares with its
      ``window`` ticks ago, 3 × 0.1 s by default): on that side now and coming from the
      front or rear (left/right nodes) or from the left or right (front/rear nodes) gives
      ``front2left`` and the like, on that side otherwise gives the plain side state, not
      on that side gives ``none``.
    """
    near = truth.nearest
    out: dict[str, str] = {}
    if near is None or near.distance > sensing_range:
        out["position_of_obstacles"] = "none"
        for node in _TO_SIDE:
            out[node] = "none"
        return out
    out["position_of_obstacles"] = near.sector
    out["distance_of_obstacles"] = "go_away" if near.receding else "approach"
    then = side_sector(near.bearing_deg - near.bearing_rate_deg * float(lookback_s))
    for node, (side, came_from, default) in _TO_SIDE.items():
        out[node] = came_from.get(then, default) if near.side == side else "none"
    return out


class TruthTracker:
    """:func:`situation` tick by tick: keeps the previous observation for the velocities.

    ``reset(layout, observation)`` at the start of an episode (every body still),
    ``update(observation)`` after every world step; both return the :class:`Situation`.
    :meth:`states` maps a situation with :func:`situation_states`, using this tracker's
    ``sensing_range`` (default the IR range) and ``lookback_s`` (default three control
    steps, the perception's default window).

    The Khepera perception declares this class as its ground truth (the ``truth``
    metadata of the registered ``khepera`` perception), which is how the control loop
    finds it for ``--truth`` traces and the ``oracle-bias`` arm.
    """

    def __init__(self, scenario: Scenario, sensing_range: float = IR_RANGE, lookback_s: float | None = None) -> None:
        self.scenario = scenario
        self.dt = float(scenario.control_step)
        self.sensing_range = float(sensing_range)
        self.lookback_s = 3 * self.dt if lookback_s is None else float(lookback_s)
        self._layout: Layout | None = None
        self._before: Observation | None = None

    def reset(self, layout: Layout, observation: Observation) -> Situation:
        self._layout = layout
        self._before = observation
        return situation(self.scenario, layout, observation)

    def update(self, observation: Observation) -> Situation:
        if self._layout is None:
            raise RuntimeError("TruthTracker.update before reset")
        before, self._before = self._before, observation
        return situation(self.scenario, self._layout, observation, before, self.dt)

    def states(self, truth: Situation) -> dict[str, str]:
        """``truth`` as the paper model's situation-node states (:func:`situation_states`)."""
        return situation_states(truth, self.sensing_range, self.lookback_s)
