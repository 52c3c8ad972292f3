"""The ``khepera-motion`` perception: the paper's perception plus the robot's own motion.

The paper's perception (``khepera``) judges where an obstacle moves by which sectors see
it now and a few ticks ago, in the robot's frame: when the robot turns, a static
obstacle sweeps from sector to sector and reads as moving. This perception adds the
``odometry`` sensor (the robot's pose from its wheel encoders) and places what the IR
sensors see in the *world*: each sensor that sees something (reading above
``presence_threshold``) gives a point at its inverted IR distance
(:data:`~bayesarb_khepera.sensors.IR_TABLE_MM`) plus ``obstacle_radius`` along its
axis — an estimate of the obstacle's centre — weighted by its reading; the weighted mean
is moved to the world frame with the odometry pose. A static obstacle's centre stays put
however the robot turns or drives; a moving one's moves. The least-squares slope of the
centre over the last ``motion_window`` ticks in which it was seen is the obstacle's own
velocity, and, turned into the robot frame, its course.

It gives everything the ``khepera`` perception gives (the same parameters, unchanged
defaults) plus soft evidence on ``motion_seen`` (:data:`MOTION_STATES`):

* ``none``: no sensor sees anything;
* ``static``: seen, and its centre holds still in the world;
* ``crossing``: moving across the robot's heading (the lateral part dominates);
* ``oncoming``: moving against the robot's heading;
* ``same_way``: moving along the robot's heading.

Likelihood: with ``p`` the probability that the obstacle moves (a logistic in its speed
per tick, centred on ``moving_step``, width ``moving_step / 2``) and its course φ in the
robot frame, ``static`` gets ``1 - p`` and the three courses share ``p`` as ``sin²φ``,
``max(0, -cos φ)²`` and ``max(0, cos φ)²``; every state has the ``floor``. Before two
sightings the motion is uninformative (all seen states 1, ``none`` the floor).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from bayesarb.bayesnet import Evidence
from bayesarb.interfaces import Percept

from ._params import build, in_range
from .perception import MAX_WINDOW, KheperaPerception
from .sensors import IR_TABLE_MM, IR_TABLE_VALUES, KHEPERA_RADIUS, SENSOR_AXES, SENSOR_COS, SENSOR_SIN

__all__ = ["MOTION_STATES", "MOTION_NODE", "MotionPerception", "make_motion_perception", "ir_distance",
           "motion_class", "sighting_centre", "RangeTrack"]

MOTION_NODE = "motion_seen"
AHEAD_NODE = "ahead_seen"
BEHIND_NODE = "behind_seen"
RECEDING_NODE = "receding"
_REAR = np.array([6, 7])
MOTION_STATES = ("none", "static", "crossing", "oncoming", "same_way")

# the IR table inverted: value -> distance (metres); the table falls strictly
_VALUES_UP = IR_TABLE_VALUES[::-1]
_MM_UP = IR_TABLE_MM[::-1]


def ir_distance(value: np.ndarray) -> np.ndarray:
    """Distance (metres) from the sensor at which the noiseless IR response is ``value``."""
    return np.interp(np.asarray(value, dtype=float), _VALUES_UP, _MM_UP) / 1000.0


def sighting_centre(ir: np.ndarray, sensors: np.ndarray, body_radius: float,
                    obstacle_radius: float) -> tuple[float, float]:
    """Where the sensors ``sensors`` (indices or a mask) place what they see, in the robot
    frame: each at ``body_radius`` + its inverted IR distance + ``obstacle_radius`` along
    its axis, weighted by its reading."""
    w = ir[sensors]
    reach = body_radius + ir_distance(w) + obstacle_radius
    return float(np.dot(w, reach * SENSOR_COS[sensors]) / w.sum()), float(np.dot(w, reach * SENSOR_SIN[sensors]) / w.sum())


def motion_class(state: str) -> str:
    """``none``, ``static`` or ``moving`` for a :data:`MOTION_STATES` state."""
    return state if state in ("none", "static") else "moving"


class RangeTrack:
    """The range to what the front sensors see, tick by tick, against the robot's own travel.

    Each :meth:`update` (one a tick) where a sensor of ``sensors`` reads above
    ``threshold``, the strongest gives a range (its inverted IR distance) and a bearing
    (its axis); the track is cleared on a tick with none. For a static obstacle the range
    shrinks by the robot's own forward travel (odometry, since the last update) times the
    cosine of the bearing; the *residual* — the range change plus that travel — is the
    obstacle's own motion along the line of sight (metres per tick, positive away).
    :meth:`update` returns its mean over the track's ticks once it holds ``ticks``
    sightings, else ``None``. The perception's ``receding`` and ``left behind`` read it
    (:meth:`MotionPerception.line_of_sight_residual`), and so does ``back_away``'s swing.
    """

    def __init__(self, sensors: np.ndarray, threshold: float, ticks: int) -> None:
        self.sensors = np.asarray(sensors, dtype=int)
        self.threshold = float(threshold)
        self._track: deque[tuple[float, float, float]] = deque(maxlen=int(ticks))
        self._pose: tuple[float, float, float] | None = None

    def clear(self) -> None:
        """Forget the track and the last pose (a new episode, or a gap in the updates)."""
        self._track.clear()
        self._pose = None

    def update(self, ir: np.ndarray, odometry: np.ndarray) -> float | None:
        last, self._pose = self._pose, (float(odometry[0]), float(odometry[1]), float(odometry[2]))
        front = ir[self.sensors]
        k = int(np.argmax(front))
        if front[k] <= self.threshold:
            self._track.clear()
            return None
        travel = 0.0
        if last is not None:
            lx, ly, lh = last
            travel = (self._pose[0] - lx) * math.cos(lh) + (self._pose[1] - ly) * math.sin(lh)
        self._track.append((float(ir_distance(front[k])), float(SENSOR_AXES[self.sensors[k]]), travel))
        if len(self._track) < (self._track.maxlen or 0):
            return None
        t = list(self._track)
        return sum(t[i][0] - t[i - 1][0] + t[i][2] * math.cos(t[i - 1][1]) for i in range(1, len(t))) / (len(t) - 1)


class MotionPerception(KheperaPerception):
    """``khepera`` plus ``motion_seen`` from IR and odometry (see the module docstring).

    Args (besides the ``khepera`` perception's):
        motion_window: ticks of sightings the velocity is fitted over (default 4).
        moving_step: metres per tick at which the obstacle is as likely moving as not
            (default 0.002: 2 cm/s at the usual 0.1 s control step; the obstacles of the
            shipped scenarios move 0.5 cm per tick).
        obstacle_radius: metres from the seen surface to the centre estimate (0.035:
            a Khepera-sized disc).
        body_radius: where the sensors sit (default the Khepera II's 0.035 m).
        stall_distance: metres the odometry must move over a tick of ``back_away`` for
            ``behind_seen`` to be read from the rear sensors (default 0.001); less, and
            the robot is held from behind: ``behind_seen`` is ``[floor, 1]``.
        track_threshold: front IR reading above which a sighting enters the range track
            of ``receding`` (default 60, above the 5 % noise bound of 51).
        recede_ticks: sightings in that track before ``receding`` says anything (3).
        recede_step: metres per tick of the obstacle's own motion away along the line of
            sight at which ``receding`` is even (default 0.0015).
        follow_ticks: ticks of ``back_away`` after which a front reading that has not
            fallen by ``follow_margin`` over them makes ``behind_seen`` ``[floor, 1]``:
            the obstacle follows at the robot's reversing speed and backing off gains
            nothing (default 30; 0 turns the check off).
        follow_margin: IR units the front reading must fall by over ``follow_ticks``
            (default 30).
        left_softness: the width ``ahead_seen`` is read with while the obstacle ahead is
            *left behind* (default 10, against the perception's ``softness``; ``None``
            reads it with ``softness``, which turns the rule off): a tick of
            ``back_away`` brought the front reading below ``near_threshold``, and the
            range track's residual (:meth:`line_of_sight_residual`) is at least
            ``-left_margin``: it did not approach on its own. It holds until the front
            reading drops to ``track_threshold`` or the residual falls below
            ``-left_margin``. Without it, a static cylinder ahead kept the encounter
            filter on *fresh*: each reverse took the reading just below the near
            threshold, where the soft ``ahead_seen`` says little, light following drove
            the robot back into it, and the robot went back and forth for seconds.
        left_margin: metres per tick of own approach along the line of sight that end
            *left behind* (default 0: any approach on its own).

    Besides ``motion_seen`` it gives ``ahead_seen`` (a front sensor reads near),
    ``behind_seen`` (a rear sensor reads near, a reverse stalled, or a reverse that does
    not open the gap) and ``receding``
    (:meth:`receding_likelihood`); ``docs/robot-kit.md`` has the measured accuracy.
    """

    name = "khepera-motion"
    sensors = ("ir", "light", "odometry")

    def __init__(self, *, motion_window: int = 6, moving_step: float = 0.002, obstacle_radius: float = 0.035,
                 body_radius: float = KHEPERA_RADIUS, turn_limit: float = math.pi,
                 bearing_spread: tuple[float, float] | list[float] = (0.08, 0.25), range_sigma: float = 0.003,
                 turn_spread: float = 3.0, stall_distance: float = 0.001, track_threshold: float = 60.0,
                 recede_ticks: int = 3, recede_step: float = 0.0015, follow_ticks: int = 30,
                 follow_margin: float = 30.0, left_softness: float | None = 10.0,
                 left_margin: float = 0.0, **params: Any) -> None:
        super().__init__(**params)
        self.motion_window = int(in_range("motion_window", motion_window, 1, MAX_WINDOW))
        self.moving_step = float(in_range("moving_step", moving_step, 0, 1, lo_open=True))
        self.obstacle_radius = float(in_range("obstacle_radius", obstacle_radius, 0, 1))
        self.body_radius = float(in_range("body_radius", body_radius, 0, 1, lo_open=True))
        self.turn_limit = float(in_range("turn_limit", turn_limit, 0, math.pi, lo_open=True))
        spread = [float(v) for v in bearing_spread]
        if len(spread) != 2 or not all(0.0 <= v <= math.pi for v in spread):
            raise ValueError(f"bearing_spread must be two angles in [0, pi] (radians), got {bearing_spread!r}")
        self.bearing_spread = (spread[0], spread[1])
        self.range_sigma = float(in_range("range_sigma", range_sigma, 0, 1, lo_open=True))
        self.turn_spread = float(in_range("turn_spread", turn_spread, 0, 100))
        self._last_heading: float | None = None
        self._last_pose: tuple[float, float, float] | None = None
        self.stall_distance = float(in_range("stall_distance", stall_distance, 0, 1))
        self.track_threshold = float(in_range("track_threshold", track_threshold, 0, 2 * 1023.0))
        self.recede_ticks = int(in_range("recede_ticks", recede_ticks, 2, MAX_WINDOW))
        self.recede_step = float(in_range("recede_step", recede_step, 0, 1, lo_open=True))
        self._range_track = RangeTrack(self.near_sensors, self.track_threshold, self.recede_ticks)
        self.follow_ticks = int(in_range("follow_ticks", follow_ticks, 0, MAX_WINDOW))
        self.follow_margin = float(in_range("follow_margin", follow_margin, 0, 2 * 1023.0))
        self._front_history: deque[float] = deque(maxlen=self.follow_ticks + 1)
        self._reversing = 0
        self.left_softness = self.softness if left_softness is None else \
            float(in_range("left_softness", left_softness, 0, 2 * 1023.0, lo_open=True))
        self.left_margin = float(in_range("left_margin", left_margin, -1, 1))
        self._left = False
        self.evidence_nodes = {**(self.evidence_nodes or {}), MOTION_NODE: MOTION_STATES, AHEAD_NODE: ("no", "yes"), BEHIND_NODE: ("no", "yes"),
                               RECEDING_NODE: ("no", "yes")}
        self._track: deque[tuple[int, float, float, float, float, float]] = deque(maxlen=self.motion_window + 1)
        self._tick = 0
        #: the last tick's estimate, for reports: (speed per tick, course in the robot frame, radians) or None
        self.last_motion: tuple[float, float] | None = None

    def reset(self) -> None:
        super().reset()
        self._track.clear()
        self._tick = 0
        self._last_heading = None
        self._last_pose = None
        self._range_track.clear()
        self._front_history.clear()
        self._reversing = 0
        self.last_motion = None
        self._left = False

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        percept = super().perceive(readings, previous_behavior)
        soft = dict(percept.evidence.soft)
        ir = np.asarray(readings["ir"], dtype=float)
        odometry = np.asarray(readings["odometry"], dtype=float)
        soft[MOTION_NODE] = self.motion_likelihood(ir, odometry)
        residual = self.line_of_sight_residual(ir, odometry)
        soft[RECEDING_NODE] = self.receding_likelihood(residual)
        front = float(ir[self.near_sensors].max())
        # left behind: a reverse brought the front reading below near_threshold while what
        # it sees did not approach on its own; until it is out of sight or approaches,
        # ahead_seen is read sharply (left_softness), so the encounter filter learns within
        # a tick or two that it is out of reach instead of backing off again and again
        if front <= self.track_threshold or (residual is not None and residual < -self.left_margin):
            self._left = False
        elif previous_behavior == "back_away" and front < self.near_threshold and residual is not None:
            self._left = True
        soft[AHEAD_NODE] = self.near_likelihood(ir, self.near_sensors, self.left_softness if self._left else None)
        behind = self.near_likelihood(ir, _REAR)
        # reversing that moved the robot less than ``stall_distance`` over the tick: it is
        # held from behind by something its rear sensors miss (a wall met at an angle)
        if previous_behavior == "back_away" and self._last_pose is not None and \
                math.dist(self._last_pose[:2], odometry[:2]) < self.stall_distance:
            behind = [self.floor, 1.0]
        # reversing for ``follow_ticks`` ticks without the front reading falling: it
        # follows at the robot's own reversing speed, and backing off gains nothing
        self._reversing = self._reversing + 1 if previous_behavior == "back_away" else 0
        self._front_history.append(front)
        if self.follow_ticks and self._reversing >= self.follow_ticks and \
                front >= self._front_history[0] - self.follow_margin:
            behind = [self.floor, 1.0]
        soft[BEHIND_NODE] = behind
        self._last_pose = (float(odometry[0]), float(odometry[1]), float(odometry[2]))
        return Percept(percept.propositions, Evidence(hard=dict(percept.evidence.hard), soft=soft))

    def line_of_sight_residual(self, ir: np.ndarray, odometry: np.ndarray) -> float | None:
        """What the front sensors (``near_sensors``, above ``track_threshold``) see, its own
        motion along the line of sight (metres per tick, positive away), averaged over the
        last ``recede_ticks`` sightings, or ``None`` while the track is shorter: the
        perception's :class:`RangeTrack`, updated every tick."""
        return self._range_track.update(ir, odometry)

    def receding_likelihood(self, residual: float | None) -> list[float]:
        """``[no, yes]``: whether what the front sensors see moves away on its own — the
        :meth:`line_of_sight_residual` through a logistic centred on ``recede_step``
        metres per tick, ``recede_step / 2`` wide; uninformative without one."""
        if residual is None:
            return [1.0, 1.0]
        z = (residual - self.recede_step) / (0.5 * self.recede_step)
        p = 0.5 * (1.0 + math.tanh(0.5 * max(min(z, 50.0), -50.0)))
        return [self.floor + (1.0 - p), self.floor + p]

    def near_likelihood(self, ir: np.ndarray, sensors: np.ndarray, softness: float | None = None) -> list[float]:
        """``[no, yes]``: a logistic in the highest reading of ``sensors``, centred on
        ``near_threshold``, ``softness / 2`` wide (default: the perception's ``softness``)."""
        z = (float(ir[sensors].max()) - self.near_threshold) / (0.5 * (self.softness if softness is None else softness))
        near = 0.5 * (1.0 + math.tanh(0.5 * z))
        return [1.0 - near, near]

    def _fit(self) -> tuple[float, float, np.ndarray]:
        """Weighted least squares for a constant velocity through the track: each
        sighting weighs along its line of sight by the range precision and across it by
        its spread. Returns the velocity (metres per tick) and its covariance."""
        t0 = sum(p[0] for p in self._track) / len(self._track)
        a = np.zeros((4, 4))
        b = np.zeros(4)
        inv_r = 1.0 / self.range_sigma ** 2
        for tick, px, py, ux, uy, across in self._track:
            t = tick - t0
            inv_t = 1.0 / max(across, 1e-6) ** 2
            w = inv_r * np.array([[ux * ux, ux * uy], [ux * uy, uy * uy]]) + \
                inv_t * np.array([[uy * uy, -ux * uy], [-ux * uy, ux * ux]])
            a[:2, :2] += w
            a[:2, 2:] += w * t
            a[2:, :2] += w * t
            a[2:, 2:] += w * t * t
            wp = w @ np.array([px, py])
            b[:2] += wp
            b[2:] += wp * t
        cov = np.linalg.pinv(a)
        theta = cov @ b
        return float(theta[2]), float(theta[3]), cov[2:, 2:]

    def motion_likelihood(self, ir: np.ndarray, odometry: np.ndarray) -> list[float]:
        """The ``motion_seen`` likelihood of this tick (updates the track)."""
        tick = self._tick
        self._tick += 1
        f = self.floor
        x, y, heading = (float(v) for v in odometry)
        turned = 0.0 if self._last_heading is None else abs(math.remainder(heading - self._last_heading, 2 * math.pi))
        self._last_heading = heading
        seen = ir > self.presence_threshold
        if not seen.any():
            self._track.clear()
            self.last_motion = None
            return [1.0, f, f, f, f]
        if turned > self.turn_limit:
            # while the robot turns, a sighting's bearing is its sensor's (eight sensors,
            # 35-70 degrees apart) and sweeps with the robot: no evidence about motion, and
            # the track restarts once it drives straight again
            self._track.clear()
            self.last_motion = None
            return [f, 1.0, 1.0, 1.0, 1.0]
        cx, cy = sighting_centre(ir, seen, self.body_radius, self.obstacle_radius)
        # how well the sighting fixes the centre: along the line of sight to the IR
        # distance's precision; across it, one sensor leaves it anywhere in that sensor's
        # share of the ring
        c, s = math.cos(heading), math.sin(heading)
        rng = math.hypot(cx, cy)
        ux, uy = (c * cx - s * cy) / rng, (s * cx + c * cy) / rng   # the line of sight, world frame
        # a turn sweeps the sensors over the obstacle: the bearing is as uncertain again
        # as the angle turned over the tick
        across = (self.bearing_spread[1 if int(seen.sum()) == 1 else 0] + self.turn_spread * turned) * rng
        if self._track and tick - self._track[-1][0] > 2:
            self._track.clear()  # lost for more than a tick: a new sighting
        self._track.append((tick, x + rng * ux, y + rng * uy, ux, uy, across))
        if len(self._track) < 3:
            self.last_motion = None
            return [f, 1.0, 1.0, 1.0, 1.0]
        vx, vy, cov = self._fit()
        speed = math.hypot(vx, vy)
        if speed > 0.0:
            dx, dy = vx / speed, vy / speed
            se = math.sqrt(max(dx * dx * cov[0, 0] + 2 * dx * dy * cov[0, 1] + dy * dy * cov[1, 1], 0.0))
        else:
            se = math.sqrt(max(cov[0, 0], cov[1, 1]))
        # the velocity in the robot frame
        course = math.atan2(-s * vx + c * vy, c * vx + s * vy)
        self.last_motion = (speed, course)
        z = (speed - self.moving_step) / (0.5 * self.moving_step + se)
        p = 1.0 / (1.0 + math.exp(-max(min(z, 50.0), -50.0)))
        cos_c, sin_c = math.cos(course), math.sin(course)
        return [f, f + (1.0 - p), f + p * sin_c * sin_c, f + p * max(0.0, -cos_c) ** 2,
                f + p * max(0.0, cos_c) ** 2]


def make_motion_perception(**params: Any) -> MotionPerception:
    """The registered ``khepera-motion`` factory: checks parameter names and values,
    its own and the ``khepera`` perception's it hands on."""
    return build(MotionPerception, "perception", "khepera-motion", params)
