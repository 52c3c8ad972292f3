"""What the core knows about the robot: only what its kit declares when it registers.

A perception's registration may carry, as metadata::

    register("khepera", make_perception,
             avoidance_behaviors="turn_left,turn_right",  # the behaviors that turn away
             obstacle_near_proposition="near_obstacle",     # the proposition "an obstacle is near"
             behavior_codes="go_straight,turn_left,turn_right,follow_light")  # plot order

From these the core counts avoidances (:meth:`RobotTerms.starts_avoidance`: the episode
summary, ``bayesarb explain`` and the plots use this one rule) and orders the behavior
axis of the plots. A kit that declares nothing gets no avoidances counted and its
behaviors coded in the order they first run. Nothing here names a robot.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["RobotTerms", "NO_TERMS", "terms_of", "registered_terms"]


def _names(value: Any) -> tuple[str, ...]:
    """Metadata lists arrive as a comma-separated string (plain metadata stays printable
    by ``bayesarb plugins``) or as a sequence of names."""
    if value is None:
        return ()
    if isinstance(value, str):
        return tuple(v.strip() for v in value.split(",") if v.strip())
    return tuple(str(v) for v in value)


@dataclass(frozen=True)
class RobotTerms:
    """The robot kit's words for what the core reports on."""

    #: behaviors that start an avoidance manoeuvre when selected with an obstacle near
    avoidance_behaviors: frozenset[str] = frozenset()
    #: the proposition meaning "an obstacle is near" (``None``: the kit has none)
    obstacle_near: str | None = None
    #: behaviors in the order of the plots' behavior axis (codes 1, 2, ...)
    behavior_order: tuple[str, ...] = ()

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, Any]) -> RobotTerms:
        """The terms a perception registration declares (see the module docstring)."""
        near = metadata.get("obstacle_near_proposition")
        return cls(frozenset(_names(metadata.get("avoidance_behaviors"))), None if near is None else str(near),
                   _names(metadata.get("behavior_codes")))

    @classmethod
    def from_json(cls, doc: Mapping[str, Any] | None) -> RobotTerms:
        """The terms as :meth:`to_json` wrote them into a results folder's summary."""
        if not doc:
            return NO_TERMS
        near = doc.get("obstacle_near_proposition")
        return cls(frozenset(_names(doc.get("avoidance_behaviors"))), None if near is None else str(near),
                   _names(doc.get("behavior_codes")))

    def to_json(self) -> dict[str, Any]:
        return {"avoidance_behaviors": sorted(self.avoidance_behaviors),
                "obstacle_near_proposition": self.obstacle_near,
                "behavior_codes": list(self.behavior_order)}

    def starts_avoidance(self, selected: str | None, running: str | None, propositions: Collection[str]) -> bool:
        """Whether a tick starts an avoidance: an avoidance behavior is selected that was
        not already running, while the obstacle-near proposition holds."""
        return (selected in self.avoidance_behaviors and selected != running
                and self.obstacle_near is not None and self.obstacle_near in propositions)

    def behavior_codes(self, extra: Iterable[str] = ()) -> dict[str, int]:
        """Plot codes: the declared order first, then ``extra`` names in order."""
        table = {name: k for k, name in enumerate(self.behavior_order, start=1)}
        for name in extra:
            if name not in table:
                table[name] = len(table) + 1
        return table


#: the terms of a kit that declares none
NO_TERMS = RobotTerms()


def terms_of(scenario: Any, host: Any = None) -> RobotTerms:
    """The terms the scenario's perception declares (on ``host``, by default the
    process's); none when the perception is not registered."""
    if host is None:
        from .plugins import get_host

        host = get_host()
    name = scenario.controller.perception
    if name not in host.names("perception"):
        return NO_TERMS
    return RobotTerms.from_metadata(host.get("perception", name).metadata)


def registered_terms(host: Any = None) -> RobotTerms:
    """For a trace whose perception is unknown (no scenario beside it): the terms of the
    registered perceptions that declare any, when they agree (the first such otherwise)."""
    if host is None:
        from .plugins import get_host

        host = get_host()
    declared = [t for t in (RobotTerms.from_metadata(host.get("perception", n).metadata)
                            for n in host.names("perception")) if t != NO_TERMS]
    return declared[0] if declared else NO_TERMS
