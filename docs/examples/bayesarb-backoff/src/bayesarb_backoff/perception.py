"""The ``khepera-bumper`` perception: the Khepera kit's perception plus bumper propositions."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from bayesarb.interfaces import Percept, Perception

__all__ = ["BumperPerception", "BUMP_PROPOSITIONS"]

BUMP_PROPOSITIONS = ("bumped", "bumped_left", "bumped_right")


class BumperPerception(Perception):
    """Wraps the registered ``khepera`` perception (looked up through the plugin host, so
    this plugin needs no import of the kit) and adds ``bumped``, ``bumped_left`` and
    ``bumped_right``. While bumped, ``nothing`` is withdrawn: something is there."""

    name = "khepera-bumper"
    sensors = ("ir", "light", "bumper")

    def __init__(self, base: str = "khepera", **params: Any) -> None:
        from bayesarb.plugins import get_host

        self.base = get_host().create("perception", base, **params)
        missing = [s for s in self.base.sensors if s not in self.sensors]
        if missing:
            raise ValueError(f"perception {base!r} reads sensors {missing} that khepera-bumper does not provide")
        # the contract with the networks: the base's, plus the bump propositions
        base_props = self.base.propositions
        self.propositions = None if base_props is None else (*base_props, *BUMP_PROPOSITIONS)
        self.evidence_nodes = self.base.evidence_nodes
        self.previous_behavior_node = self.base.previous_behavior_node
        self.reported_behaviors = self.base.reported_behaviors

    def reset(self) -> None:
        self.base.reset()

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        percept = self.base.perceive(readings, previous_behavior)
        bumper = np.asarray(readings.get("bumper", np.zeros(2)), dtype=float)
        props = set(percept.propositions)
        if bumper[0] > 0.5:
            props.add("bumped_left")
        if bumper[1] > 0.5:
            props.add("bumped_right")
        if bumper.max(initial=0.0) > 0.5:
            props.add("bumped")
            props.discard("nothing")
        return Percept(frozenset(props), percept.evidence)
