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
from collections.abc import Mapping
from typing import Any

import numpy as np

from bayesarb.bayesnet import Evidence
from bayesarb.errors import InputError
from bayesarb.interfaces import Percept, Perception

from ._params import build, in_range
from .sensors import FULL_SCALE

__all__ = [
    "EVIDENCE_NODES",
    "PROPOSITIONS",
    "BEHAVIOR_STATES",
    "SECTORS",
    "KheperaPerception",
    "make_perception",
]

BEHAVIOR_STATES = ("go_straight", "turn_left", "turn_right", "follow_light", "none")

EVIDENCE_NODES: dict[str, tuple[str, ...]] = {
    **{f"distance{i}": ("near", "far") for i in range(8)},
    "distance_of_obstacles": ("approach", "go_away"),
    "previous_behavior": BEHAVIOR_STATES,
    "left_object": ("front2left", "left", "rear2left", "none"),
    "right_object": ("front2right", "right", "rear2right", "none"),
    "front_object": ("left2front", "front", "right2front", "none"),
    "rear_object": ("left2rear", "rear", "right2rear", "none"),
}
"""Evidence node name -> its states in order. ``previous_behavior`` is hard evidence;
every other node gets soft evidence (a likelihood per state)."""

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
_L, _F, _R, _B = 0, 1, 2, 3  # sector order in the arrays below
_SECTOR_PROPS = tuple((f"obstacle_{sector}", i, j) for sector, (i, j) in SECTORS.items())
_DISTANCE_NODES = tuple(f"distance{i}" for i in range(8))


#: the longest history (ticks) the trend and direction nodes may look back over
MAX_WINDOW = 1000


def _logistic(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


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
    """

    name = "khepera"
    sensors = ("ir", "light")
    propositions = PROPOSITIONS
    evidence_nodes = EVIDENCE_NODES

    def __init__(self, near_threshold: float = 200.0, presence_threshold: float = 100.0, softness: float = 50.0,
                 near_light_level: float = 150.0, shade_level: float = 800.0, goal_level: float = 900.0,
                 window: int = 3, trend_scale: float = 30.0, floor: float = 0.05,
                 near_sensors: tuple[int, ...] | list[int] = (0, 1, 2, 3, 4, 5)) -> None:
        # levels and thresholds are IR or light readings, 0..1023; one step past full scale
        # (1024) is legitimate and means "never reached"
        for key, value in (("near_threshold", near_threshold), ("presence_threshold", presence_threshold),
                           ("near_light_level", near_light_level), ("shade_level", shade_level),
                           ("goal_level", goal_level)):
            in_range(key, value, 0, 2 * FULL_SCALE)
        in_range("softness", softness, 0, 10 * FULL_SCALE, lo_open=True)
        in_range("trend_scale", trend_scale, 0, 10 * FULL_SCALE, lo_open=True)
        in_range("window", window, 1, MAX_WINDOW)
        if int(window) < 1:
            raise ValueError(f"window must be at least 1 tick, got {window!r}")
        if not 0.0 <= float(floor) < 0.5:
            raise ValueError(f"floor must lie in [0, 0.5), got {floor!r}")
        if float(softness) <= 0 or float(trend_scale) <= 0:
            raise ValueError("softness and trend_scale must be positive")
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
        self.near_sensors = np.array(sorted(set(sensors)))
        self._near_list = self.near_sensors.tolist()
        self._history: deque[np.ndarray] = deque(maxlen=self.window + 1)
        # per history entry, what perceive() computed from it: its peak and its sector presence
        self._peaks: deque[float] = deque(maxlen=self.window + 1)
        self._presence: deque[list[float]] = deque(maxlen=self.window + 1)
        # the two logistics of perceive() in one numpy call: (ir - centre) / softness for
        # the near likelihood (first 8) and the sector presence (last 8)
        self._centres = np.array([self.near_threshold] * 8 + [self.presence_threshold] * 8)
        self._t_cache: dict[int, tuple[np.ndarray, float]] = {}

    def reset(self) -> None:
        self._history.clear()
        self._peaks.clear()
        self._presence.clear()

    # -- pieces (public so tests and tools can look at them) --------------------------
    def _soft(self, p: np.ndarray | float) -> np.ndarray:
        return self.floor + (1.0 - 2.0 * self.floor) * np.asarray(p, dtype=float)

    def distance_likelihoods(self, ir: np.ndarray) -> np.ndarray:
        """``(8, 2)`` likelihoods [near, far]: a logistic in the IR value centred on
        ``near_threshold`` with scale ``softness``, floored."""
        p = _logistic((ir - self.near_threshold) / self.softness)
        return np.stack([self._soft(p), self._soft(1.0 - p)], axis=1)

    def sector_presence(self, ir: np.ndarray) -> np.ndarray:
        """Per sector (left, front, right, rear), how surely an obstacle is there, in [0, 1]."""
        p = _logistic((ir - self.presence_threshold) / self.softness)
        return np.maximum(p[0::2], p[1::2])  # sectors are sensor pairs (0,1), (2,3), (4,5), (6,7)

    def sector_distribution(self, ir: np.ndarray) -> np.ndarray:
        """Where the obstacle is, as weights over (left, front, right, rear, none) summing to 1:
        sectors share the surest presence in proportion to their own; ``none`` gets the rest."""
        s = self.sector_presence(ir)
        total, top = float(s.sum()), float(s.max())
        out = np.zeros(5)
        if total > 0.0:
            out[:4] = s / total * top
        out[4] = 1.0 - top
        return out

    def trend(self) -> float:
        """Least-squares slope of the largest IR value over the history (IR units per tick)."""
        if len(self._history) < 2:
            return 0.0
        peaks = np.array([float(h.max()) for h in self._history])
        t = np.arange(len(peaks)) - (len(peaks) - 1) / 2.0
        return float(np.dot(t, peaks) / np.dot(t, t))

    # -- the interface ---------------------------------------------------------------
    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        # Eight values per sensor: numpy only for the one vector call (the logistic) and
        # the trend's dot product, plain Python floats elsewhere. Every value is computed
        # as the public pieces above compute it (distance_likelihoods, sector_presence,
        # sector_distribution, trend), so both give the same floats.
        ir = np.asarray(readings["ir"], dtype=float)
        light = readings.get("light")
        self._history.append(ir.copy())
        irs = ir.tolist()
        peak = max(irs)
        self._peaks.append(peak)
        props: set[str] = set()
        thr = self.near_threshold
        near = [v > thr for v in irs]
        for name, i, j in _SECTOR_PROPS:
            if near[i] or near[j]:
                props.add(name)
        props.add("near_obstacle" if any(near[i] for i in self._near_list) else "nothing")
        if light is not None:
            bright = max(light.tolist()) if isinstance(light, np.ndarray) else float(np.max(light))
            if bright > self.near_light_level:
                props.add("near_light")
            if bright < self.shade_level:
                props.add("shade_area")
            if bright >= self.goal_level:
                props.add("at_goal_light")
        else:
            props.add("shade_area")

        z = (np.concatenate((ir, ir)) - self._centres) / self.softness
        p = (0.5 * (1.0 + np.tanh(0.5 * z))).tolist()
        f = self.floor
        g = 1.0 - 2.0 * f
        soft: dict[str, Any] = {}
        for key, pi in zip(_DISTANCE_NODES, p):
            soft[key] = [f + g * pi, f + g * (1.0 - pi)]
        now = [max(p[8], p[9]), max(p[10], p[11]), max(p[12], p[13]), max(p[14], p[15])]
        self._presence.append(now)

        # approach / go away: the trend of the peak reading, uninformative with no obstacle
        peak_seen = max(self._peaks)
        n_hist = len(self._peaks)
        if n_hist >= 2 and peak_seen > self.presence_threshold:
            t, tt = self._t_cache.get(n_hist) or self._t_vector(n_hist)
            trend = float(np.dot(t, np.array(self._peaks)) / tt)
            a = 1.0 / (1.0 + math.exp(-trend / self.trend_scale))
            soft["distance_of_obstacles"] = [f + g * a, f + g * (1.0 - a)]
        else:
            soft["distance_of_obstacles"] = [1.0, 1.0]

        # direction change: where the obstacle is now versus ``window`` ticks ago
        s0 = self._presence[0]
        total, top = ((s0[0] + s0[1]) + s0[2]) + s0[3], max(s0)
        if total > 0.0:
            bl, bf, br, bb = (v / total * top for v in s0)
        else:
            bl = bf = br = bb = 0.0
        bn = 1.0 - top
        n = now[_L]
        soft["left_object"] = [f + n * bf, f + n * (bl + bn + br), f + n * bb, f + 1.0 - n]
        n = now[_R]
        soft["right_object"] = [f + n * bf, f + n * (br + bn + bl), f + n * bb, f + 1.0 - n]
        n = now[_F]
        soft["front_object"] = [f + n * bl, f + n * (bf + bn + bb), f + n * br, f + 1.0 - n]
        n = now[_B]
        soft["rear_object"] = [f + n * bl, f + n * (bb + bn + bf), f + n * br, f + 1.0 - n]

        prev = previous_behavior if previous_behavior in BEHAVIOR_STATES else "none"
        return Percept(frozenset(props), Evidence(hard={"previous_behavior": prev}, soft=soft))

    def _t_vector(self, n: int) -> tuple[np.ndarray, float]:
        """The centred tick numbers of :meth:`trend` for ``n`` history entries, and t·t."""
        t = np.arange(n) - (n - 1) / 2.0
        self._t_cache[n] = (t, np.dot(t, t))
        return self._t_cache[n]


def make_perception(**params: Any) -> KheperaPerception:
    """The registered ``khepera`` factory: checks parameter names and values."""
    return build(KheperaPerception, "perception", "khepera", params)
