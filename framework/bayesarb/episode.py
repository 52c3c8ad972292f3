"""When an episode ends, and how: the one owner of the goal, collision and time-out rules.

A world reports what happened in a step: where the bodies are and the contacts
(``collision`` events). Whether that ends the episode is decided here, for every world
alike:

* a ``collision`` event of the controlled robot (``body == "robot"``) ends it as a
  collision (the first one names what was hit);
* else the robot's centre within ``goal.radius`` of the goal ends it as a success;
* else the scenario's time limit ends it as a time-out (also after
  ``ceil(time_limit / control_step) + 1`` ticks, for a world whose clock lags).

:meth:`EpisodeRules.judge` adds the ``goal`` and ``timeout`` events to the step's
events, so traces list them as before. ``goal`` or ``timeout`` events a world still
reports itself are dropped: the rules here decide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .interfaces import Event, Observation
from .scenario import Scenario

__all__ = ["EpisodeRules", "Verdict", "TIME_TOLERANCE", "OUTCOMES"]

#: s: the clock is a sum of control steps; a time within this of the limit is the limit
TIME_TOLERANCE = 1e-9
#: what an episode can end in
OUTCOMES = ("success", "collision", "timeout")
_RULED = frozenset({"goal", "timeout"})


@dataclass(frozen=True, slots=True)
class Verdict:
    """One step judged: its events (the world's plus the rules') and how the episode
    ended (``outcome`` ``None``: it goes on)."""

    events: list[Event]
    outcome: str | None = None
    collided_with: str | None = None


class EpisodeRules:
    """The goal, collision and time-out rules of one scenario."""

    def __init__(self, scenario: Scenario) -> None:
        goal = scenario.goal
        self.goal_x, self.goal_y, self.goal_radius = goal.x, goal.y, goal.radius
        self.time_limit = scenario.time_limit
        self.max_ticks = int(math.ceil(scenario.time_limit / scenario.control_step)) + 1

    def judge(self, ticks: int, obs: Observation, world_events: list[Event]) -> Verdict:
        """The verdict after ``ticks`` steps ended in ``obs`` with ``world_events``."""
        robot, time = obs.robot, obs.time
        distance = math.hypot(robot.x - self.goal_x, robot.y - self.goal_y)
        reached = distance <= self.goal_radius
        timed_out = time >= self.time_limit - TIME_TOLERANCE
        if not (world_events or reached or timed_out or ticks >= self.max_ticks):
            return _GOES_ON  # most ticks: nothing happened
        events = [e for e in world_events if e.kind not in _RULED]
        if reached:
            events.append(Event("goal", time, detail={"distance": distance}))
        if timed_out:
            events.append(Event("timeout", time))
        for e in events:
            if e.kind == "collision" and e.body == "robot":
                return Verdict(events, "collision", e.other)
        if reached:
            return Verdict(events, "success")
        if timed_out or ticks >= self.max_ticks:
            return Verdict(events, "timeout")
        return Verdict(events)


#: the verdict of a tick in which nothing happened (shared: its events are never changed)
_GOES_ON = Verdict([])
