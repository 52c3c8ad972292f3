"""The ``khepera`` perception: IR and light readings (with a short history) to the
behavior network's propositions and the Bayesian network's evidence.

:data:`EVIDENCE_NODES` is the contract with Bayesian networks built for this kit: the node
names and the order of their states. Every soft-evidence vector is a likelihood over
those states with a floor (``floor``, default 0.05), so a reading raises or lowers a
state's probability but never makes it certain or impossible.

Sectors of the eight sensors (:data:`SECTORS`): left = 0, 1; front = 2, 3;
right = 4, 5; rear = 6, 7.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from bayesarb.bayesnet import Evidence
from bayesarb.errors import InputError
from bayesarb.interfaces import NO_BEHAVIOR, Percept, Perception

from ._params import build, in_range
from .sensors import _SENSOR_RAD, FULL_SCALE, light_bearing


__all__ = [
    "EVIDENCE_NODES",
    "PROPOSITIONS",
    "BEHAVIOR_STATES",
    "SECTORS",
    "KheperaPerception",
    "make_perception",
]

#: the kit's behaviors, reported as ``previous_behavior`` out of the box
KIT_BEHAVIORS = ("go_straight", "turn_left", "turn_right", "follow_light")
BEHAVIOR_STATES = (*KIT_BEHAVIORS, NO_BEHAVIOR)

EVIDENCE_NODES: dict[str, tuple[str, ...]] = {
    **{f"distance{i}": ("near", "far") for i in range(8)},
    "distance_of_obstacles": ("approach", "go_away"),
    "previous_behavior": BEHAVIOR_STATES,
    "left_object": ("front2left", "left", "rear2left", "none"),
    "right_object": ("front2right", "right", "rear2right", "none"),
    "front_object": ("left2front", "front", "right2front", "none"),
    "rear_object": ("left2rear", "rear", "right2rear", "none"),
}
"""Evidence node name -> its states in order. ``previous_behavior`` is hard evidence
(its states grow with the perception's ``behaviors`` parameter); every other node gets
soft evidence (a likelihood per state)."""

PROPOSITIONS = (
    "nothing",
    "near_obstacle",
    "obstacle_left",
    "obstacle_right",
    "obstacle_front",
    "obstacle_rear",
    "near_light",
    "shade_area",
    "at_goal_light",
)

SECTORS: dict[str, tuple[int, int]] = {"left": (0, 1), "front": (2, 3), "right": (4, 5), "rear": (6, 7)}
_SECTOR_PROPS = tuple((f"obstacle_{sector}", i, j) for sector, (i, j) in SECTORS.items())
_DISTANCE_NODES = tuple(f"distance{i}" for i in range(8))


#: the longest history (ticks) the trend and direction nodes may look back over
MAX_WINDOW = 1000


class KheperaPerception(Perception):
    """Propositions and evidence from the ``ir`` and ``light`` sensors.

    Args:
        near_threshold: IR value above which a sensor sees an obstacle *near*
            (default 200, about 28 mm): drives ``near_obstacle``/``nothing``, the
            ``obstacle_*`` propositions and the centre of the ``distance<i>`` likelihood.
        presence_threshold: IR value above which an obstacle counts as present in a
            sector for the trend and direction nodes (default 100, about 37 mm; above
            the 5 % noise bound of 51).
        softness: IR units over which a likelihood goes from low to high (default 50).
        near_light_level: brightest light reading above which ``near_light`` holds (150).
        shade_level: brightest light reading below which ``shade_area`` holds (800).
        goal_level: brightest light reading from which ``at_goal_light`` holds (900).
        window: how many ticks back the trend and the direction change look (default 3).
        trend_scale: IR units per tick for a clearly rising or falling trend (30).
        floor: smallest likelihood of any state (0.05).
        near_sensors: the IR sensors whose *near* reading makes ``near_obstacle`` true
            and ``nothing`` false (default all six front and side sensors, 0-5); the
            ``obstacle_<sector>`` propositions and the evidence always use all eight.
        guard_sensors: more IR sensors that make ``near_obstacle`` true (and ``nothing``
            false), each only above ``guard_threshold``: sensors that look sideways see
            a collision coming only when the obstacle is very close (default none, as
            in the paper). ``[0, 5]`` with ``near_sensors: [1, 2, 3, 4]`` uses every
            sensor that can see a collision coming while driving forwards.
        guard_threshold: IR value above which a guard sensor counts (default 900,
            about 8 mm).
        light_blocked: also report ``light_blocked`` and its complement ``light_free``
            (default false). ``light_blocked`` takes the place of ``nothing`` and
            ``near_obstacle``: the obstacle situation is then one of three — nothing
            near, an obstacle near, or an obstacle holding the robot off the light — so a
            module that needs ``nothing`` or ``near_obstacle`` cannot run while the way is
            blocked, and where it never is the propositions a network uses are the
            paper's, tick for tick. Before a wall is followed: an IR sensor within
            ``±blocked_cone_deg`` of the light's bearing reads above
            ``presence_threshold`` (an obstacle between the robot and the light), and has
            on more ticks than not for ``blocked_ticks`` (a leaky count: the robot is held
            there, a local minimum; a robot passing by or a cylinder the turns get round
            never counts up, and a tick of ``back_away`` leaves the count as it was). Once a ``wall_follow`` behavior has run (until
            ``follow_light`` or ``go_straight`` runs again): an obstacle toward
            the light, or the brightest light reading not yet ``leave_margin`` above what
            it was where the wall was met (the Bug2 leaving rule, with brightness for
            the distance to the goal).
        blocked_cone_deg: half-width of the light's direction for ``light_blocked`` (60).
        leave_margin: light units brighter than where the wall was met before
            following it may stop (default 10).
        blocked_ticks: ticks an obstacle must hold toward the light before
            ``light_blocked`` first holds (default 80, eight seconds at the paper's step:
            the paper's turns get round a cylinder, or a moving robot passes, well within
            that — at most 60 ticks in 160 trials of the paper's scenarios on seeds
            other than the reported ones — while a wall holds the robot for hundreds).
        behaviors: more behaviors to report as ``previous_behavior`` (beside the kit's
            four), e.g. ``[wait]`` for a plugin's ``wait`` behavior. A behavior network
            running a behavior the perception does not report, with a Bayesian network
            that has a ``previous_behavior`` node, is refused when the run is built.
    """

    name = "khepera"
    sensors: ClassVar[Sequence[str]] = ("ir", "light")
    propositions: tuple[str, ...] = PROPOSITIONS  # with light_blocked an instance's own
    previous_behavior_node = "previous_behavior"

    def __init__(self, near_threshold: float = 200.0, presence_threshold: float = 100.0, softness: float = 50.0,
                 near_light_level: float = 150.0, shade_level: float = 800.0, goal_level: float = 900.0,
                 window: int = 3, trend_scale: float = 30.0, floor: float = 0.05,
                 near_sensors: tuple[int, ...] | list[int] = (0, 1, 2, 3, 4, 5),
                 behaviors: tuple[str, ...] | list[str] = (),
                 guard_sensors: tuple[int, ...] | list[int] = (), guard_threshold: float = 900.0,
                 light_blocked: bool = False, blocked_cone_deg: float = 60.0, leave_margin: float = 10.0,
                 blocked_ticks: int = 80) -> None:
        # levels and thresholds are IR or light readings, 0..1023; one step past full scale
        # (1024) is legitimate and means "never reached"
        for key, value in (("near_threshold", near_threshold), ("presence_threshold", presence_threshold),
                           ("near_light_level", near_light_level), ("shade_level", shade_level),
                           ("goal_level", goal_level)):
            in_range(key, value, 0, 2 * FULL_SCALE)
        in_range("softness", softness, 0, 10 * FULL_SCALE, lo_open=True)
        in_range("trend_scale", trend_scale, 0, 10 * FULL_SCALE, lo_open=True)
        in_range("window", window, 1, MAX_WINDOW)
        if not 0.0 <= float(floor) < 0.5:
            raise ValueError(f"floor must lie in [0, 0.5), got {floor!r}")
        self.near_threshold = float(near_threshold)
        self.presence_threshold = float(presence_threshold)
        self.softness = float(softness)
        self.near_light_level = float(near_light_level)
        self.shade_level = float(shade_level)
        self.goal_level = float(goal_level)
        self.window = int(window)
        self.trend_scale = float(trend_scale)
        self.floor = float(floor)
        sensors = [int(i) for i in near_sensors]
        if not sensors or any(i < 0 or i > 7 for i in sensors):
            raise InputError(f"must list IR sensor indices 0..7, got {list(near_sensors)!r}", key_path=["near_sensors"])
        if isinstance(behaviors, str) or not all(isinstance(b, str) and b for b in behaviors):
            raise ValueError(f"behaviors must be a list of behavior names, got {behaviors!r}")
        if NO_BEHAVIOR in behaviors:
            raise ValueError(f"'{NO_BEHAVIOR}' is what is reported before any selection, not a behavior")
        self.reported_behaviors = (*KIT_BEHAVIORS, *(b for b in behaviors if b not in KIT_BEHAVIORS))
        self._reported = frozenset(self.reported_behaviors)
        self.evidence_nodes = {**EVIDENCE_NODES, "previous_behavior": (*self.reported_behaviors, NO_BEHAVIOR)}
        self.near_sensors = np.array(sorted(set(sensors)))
        self._near_list = self.near_sensors.tolist()
        guards = [int(i) for i in guard_sensors]
        if any(i < 0 or i > 7 for i in guards):
            raise InputError(f"must list IR sensor indices 0..7, got {list(guard_sensors)!r}", key_path=["guard_sensors"])
        self.guard_sensors = tuple(sorted(set(guards) - set(sensors)))
        self.guard_threshold = in_range("guard_threshold", guard_threshold, 0, 2 * FULL_SCALE)
        self.light_blocked = bool(light_blocked)
        self._blocked_cos = math.cos(math.radians(in_range("blocked_cone_deg", blocked_cone_deg, 0, 180)))
        self.leave_margin = in_range("leave_margin", leave_margin, 0, FULL_SCALE)
        if self.light_blocked:
            self.propositions = (*PROPOSITIONS, "light_blocked", "light_free")
        self._met_level: float | None = None  # the brightest light where the wall was met
        self.blocked_ticks = int(in_range("blocked_ticks", blocked_ticks, 0, MAX_WINDOW))
        self._toward_count = 0
        # the history, ``window`` ticks back: each tick's peak IR value and sector presence
        self._peaks: deque[float] = deque(maxlen=self.window + 1)
        self._presence: deque[list[float]] = deque(maxlen=self.window + 1)
        # the centres of perceive()'s two logistics, one per sensor each
        self._centres = np.array([self.near_threshold] * 8 + [self.presence_threshold] * 8)
        self._centred_ticks: dict[int, tuple[np.ndarray, float]] = {}

    def reset(self) -> None:
        self._peaks.clear()
        self._presence.clear()
        self._met_level = None
        self._toward_count = 0

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        ir = np.asarray(readings["ir"], dtype=float)
        ir_values = ir.tolist()
        props = self._propositions(ir_values, readings.get("light"))
        if self.light_blocked:
            if self._blocked(ir_values, readings.get("light"), previous_behavior):
                props.difference_update(("nothing", "near_obstacle"))  # the third obstacle situation
                props.add("light_blocked")
            else:
                props.add("light_free")
        floor, scale = self.floor, 1.0 - 2.0 * self.floor
        # both logistics in one vector call: P(near) per sensor (first 8), P(an obstacle
        # is there) per sensor (last 8)
        z = (np.concatenate((ir, ir)) - self._centres) / self.softness
        p = (0.5 * (1.0 + np.tanh(0.5 * z))).tolist()
        soft: dict[str, Any] = {node: [floor + scale * p_near, floor + scale * (1.0 - p_near)]
                                for node, p_near in zip(_DISTANCE_NODES, p)}
        # a sector is as surely occupied as its surer sensor: sectors are sensor pairs
        presence = [max(p[8], p[9]), max(p[10], p[11]), max(p[12], p[13]), max(p[14], p[15])]
        self._peaks.append(max(ir_values))
        self._presence.append(presence)
        soft["distance_of_obstacles"] = self._approach_likelihood()
        soft.update(self._direction_likelihoods(presence))
        # a behavior outside the reported ones can only run with a network that has no
        # previous_behavior node (the controller checks that), where this is dropped
        prev = previous_behavior if previous_behavior in self._reported else NO_BEHAVIOR
        return Percept(frozenset(props), Evidence(hard={"previous_behavior": prev}, soft=soft))

    def _propositions(self, ir_values: list[float], light: np.ndarray | None) -> set[str]:
        props: set[str] = set()
        near = [v > self.near_threshold for v in ir_values]
        for name, i, j in _SECTOR_PROPS:
            if near[i] or near[j]:
                props.add(name)
        guard = self.guard_threshold
        props.add("near_obstacle" if any(near[i] for i in self._near_list)
                  or any(ir_values[i] > guard for i in self.guard_sensors) else "nothing")
        if light is None:
            props.add("shade_area")
            return props
        bright = max(np.asarray(light, dtype=float).tolist())
        if bright > self.near_light_level:
            props.add("near_light")
        if bright < self.shade_level:
            props.add("shade_area")
        if bright >= self.goal_level:
            props.add("at_goal_light")
        return props

    def _blocked(self, ir_values: list[float], light: np.ndarray | None, previous_behavior: str | None) -> bool:
        """``light_blocked``: an obstacle toward the light, or a wall being followed and
        the light not yet brighter by ``leave_margin`` than where the wall was met."""
        if light is None:
            return False
        bearing = light_bearing(light)
        toward = any(v > self.presence_threshold and math.cos(a - bearing) >= self._blocked_cos
                     for v, a in zip(ir_values, _SENSOR_RAD))
        # a leaky count of the ticks with an obstacle toward the light: a robot passing by
        # or a cylinder the turns get round is gone before it reaches blocked_ticks; a tick
        # spent backing off (from something that came into sight ahead) does not count:
        # that is the robot making room for an obstacle, not being held off the light
        if previous_behavior != "back_away":
            self._toward_count = (min(self._toward_count + 1, 2 * self.blocked_ticks) if toward
                                  else max(self._toward_count - 1, 0))
        bright = max(np.asarray(light, dtype=float).tolist())
        if previous_behavior == "wall_follow":
            if self._met_level is None:
                self._met_level = bright
        elif previous_behavior in ("follow_light", "go_straight"):
            self._met_level = None  # the robot left the wall for the light
        if self._met_level is None:
            return toward and self._toward_count >= self.blocked_ticks
        return toward or bright < self._met_level + self.leave_margin

    def _approach_likelihood(self) -> list[float]:
        """[approach, go_away]: a logistic in the least-squares slope of the peak IR
        reading over the history; uninformative before two ticks or with no obstacle."""
        ticks = len(self._peaks)
        if ticks < 2 or max(self._peaks) <= self.presence_threshold:
            return [1.0, 1.0]
        centred, norm = self._centred_ticks.get(ticks) or self._centre_ticks(ticks)
        slope = float(np.dot(centred, np.array(self._peaks)) / norm)
        rising = 1.0 / (1.0 + math.exp(-slope / self.trend_scale))
        floor, scale = self.floor, 1.0 - 2.0 * self.floor
        return [floor + scale * rising, floor + scale * (1.0 - rising)]

    def _centre_ticks(self, ticks: int) -> tuple[np.ndarray, float]:
        """Tick numbers ``0 .. ticks-1`` centred on their mean, and their sum of squares."""
        centred = np.arange(ticks) - (ticks - 1) / 2.0
        self._centred_ticks[ticks] = (centred, float(np.dot(centred, centred)))
        return self._centred_ticks[ticks]

    def _direction_likelihoods(self, now: Sequence[float]) -> dict[str, list[float]]:
        """Where the obstacle is now versus ``window`` ticks ago, per sector node.

        Then: the sectors share the surest presence in proportion to their own, ``none``
        gets the rest. A node's states (e.g. ``left_object``: front2left, left,
        rear2left, none) weigh how surely the obstacle is in that sector now by where it
        was; ``floor`` keeps every state possible.
        """
        then = self._presence[0]
        total, surest = sum(then), max(then)
        was_left, was_front, was_right, was_rear = ((v / total * surest for v in then) if total > 0.0
                                                    else (0.0, 0.0, 0.0, 0.0))
        was_none = 1.0 - surest
        now_left, now_front, now_right, now_rear = now
        floor = self.floor
        return {
            "left_object": [floor + now_left * was_front, floor + now_left * (was_left + was_none + was_right),
                            floor + now_left * was_rear, floor + 1.0 - now_left],
            "right_object": [floor + now_right * was_front, floor + now_right * (was_right + was_none + was_left),
                             floor + now_right * was_rear, floor + 1.0 - now_right],
            "front_object": [floor + now_front * was_left, floor + now_front * (was_front + was_none + was_rear),
                             floor + now_front * was_right, floor + 1.0 - now_front],
            "rear_object": [floor + now_rear * was_left, floor + now_rear * (was_rear + was_none + was_front),
                            floor + now_rear * was_right, floor + 1.0 - now_rear],
        }


def make_perception(**params: Any) -> KheperaPerception:
    """The registered ``khepera`` factory: checks parameter names and values."""
    return build(KheperaPerception, "perception", "khepera", params)
