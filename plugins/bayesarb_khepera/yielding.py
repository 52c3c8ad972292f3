"""Behaviors for moving obstacles, which the paper's four lack: Wait and Back Away.

* ``wait`` stops the robot (both wheels 0): an obstacle crossing ahead passes by;
* ``back_away`` drives straight backwards at ``speed * max_speed`` (default half speed):
  it opens the gap to an obstacle crossing close ahead or coming head-on.

Both run while their module is selected (their preconditions and add lists are the
turns', so a behavior network can put them where a turn would be); the motion-aware
model (``bayesarb:motion_bayes``, ``docs/models.md``) biases toward ``back_away`` while
an obstacle ahead is freshly in sight — not one it has met already, not one moving away,
and never with something behind.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand

from ._params import in_range

__all__ = ["Wait", "BackAway", "motion_scenario", "make_motion_nowalls_arm", "MOTION_BAYES", "MOTION_BN"]


class Wait(Behavior):
    """Stop: both wheels at 0, so an obstacle crossing ahead passes by."""

    name = "wait"
    preconditions = ("near_obstacle",)
    add = ("avoid_obstacle",)
    delete = ()

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class BackAway(Behavior):
    """Reverse straight: both wheels at ``-speed * max_speed`` (default half speed)."""

    name = "back_away"
    preconditions = ("near_obstacle",)
    add = ("avoid_obstacle",)
    delete = ()

    def __init__(self, speed: float = 0.5) -> None:
        self.speed = in_range("speed", speed, 0, 1)

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        v = -min(self.speed * max_speed, max_speed)
        return MotorCommand(v, v)


#: the motion-aware model (docs/models.md), as package resources
MOTION_BAYES, MOTION_BN = "bayesarb:motion_bayes", "bayesarb:motion_bn"


def motion_scenario(scenario: Any) -> Any:
    """``scenario`` with the motion-aware model — the ``khepera-motion`` perception (the
    scenario's perception parameters kept), the temporal network ``bayesarb:motion_bayes``
    on the exact engine (its encounter filter needs the joint carried from tick to tick,
    which pomegranate's loopy belief propagation cannot hand on) and the behavior network
    ``bayesarb:motion_bn`` (the paper's plus ``back_away``)."""
    ctrl = scenario.controller
    params = dict(ctrl.perception_params or {})
    params["behaviors"] = [*params.get("behaviors", []), *(b for b in ("back_away",) if b not in params.get("behaviors", []))]
    return scenario.with_overrides(**{
        "controller.behavior_network": MOTION_BN,
        "controller.bayesian_network": MOTION_BAYES,
        "controller.perception": "khepera-motion",
        "controller.perception_params": params,
        "controller.engine": "exact",
        "controller.engine_options": {},
    })


def make_motion_nowalls_arm(scenario: Any, host: Any) -> Any:
    """The ``motion-nowalls`` arm: the motion-aware model without wall following
    (:func:`motion_scenario`), the ablation of the ``motion`` arm's ``wall_follow``."""
    from bayesarb.control import Controller

    return Controller(motion_scenario(scenario), arm="motion-nowalls", host=host, bias="bayes")
