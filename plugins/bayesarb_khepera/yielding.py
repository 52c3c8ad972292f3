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
from .motion_perception import RangeTrack
from .sensors import SENSOR_SIN

__all__ = ["Wait", "BackAway", "motion_scenario", "make_motion_nowalls_arm", "MOTION_BAYES", "MOTION_BN"]

_FRONT = np.array([1, 2, 3, 4])  # the sensors ahead (the motion model's near_sensors)


class Wait(Behavior):
    """Stop: both wheels at 0, so an obstacle crossing ahead passes by."""

    name = "wait"
    preconditions = ("near_obstacle",)
    add = ("avoid_obstacle",)
    delete = ()

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class BackAway(Behavior):
    """Reverse: both wheels at ``-speed * max_speed`` (default half speed), straight back.

    With ``swing`` above 0 the reverse swings the front away from what the IR sensors
    see once it proves static: while the front range residual (the obstacle's own motion
    along the line of sight, :class:`~bayesarb_khepera.motion_perception.RangeTrack`
    over the last ``swing_ticks`` ticks of this reverse) is within ``swing_tol`` metres
    per tick of 0, the wheels are ``(v + s, v - s)`` with ``s = swing * max_speed * side``
    and ``side = Σ ir_i sin θ_i / Σ ir_i`` (θ_i the sensor axes, positive to the left),
    each wheel capped at ``max_speed``. A static cylinder is then left with the robot
    turned off it instead of facing it again; an obstacle that moves on its own is
    backed away from straight. The swing reads the ``odometry`` sensor (the
    ``khepera-motion`` perception has it). Defaults: ``swing`` 0 (off), ``swing_tol``
    0.001, ``swing_ticks`` 3, the track's IR threshold ``swing_threshold`` 60 on the
    front sensors 1-4. With ``swing_hold`` the swing, once the residual has said static,
    holds for the rest of the reverse. ``docs/models.md`` has what it does to the
    ``motion`` arm (rejected on the tuning seeds; the arm keeps ``swing`` 0).
    """

    name = "back_away"
    preconditions = ("near_obstacle",)
    add = ("avoid_obstacle",)
    delete = ()

    def __init__(self, speed: float = 0.5, swing: float = 0.0, swing_tol: float = 0.001, swing_ticks: int = 3,
                 swing_threshold: float = 60.0, swing_hold: bool = False) -> None:
        self.speed = in_range("speed", speed, 0, 1)
        self.swing = float(in_range("swing", swing, 0, 1))
        self.swing_tol = float(in_range("swing_tol", swing_tol, 0, 1))
        self.swing_ticks = int(in_range("swing_ticks", swing_ticks, 2, 100))
        self.swing_threshold = float(in_range("swing_threshold", swing_threshold, 0, 2 * 1023.0))
        if not isinstance(swing_hold, bool):
            raise ValueError(f"swing_hold must be true or false, got {swing_hold!r}")
        self.swing_hold = swing_hold
        self.sensors = ("ir", "odometry") if self.swing > 0 else ()
        self._held = False
        self._track = RangeTrack(_FRONT, self.swing_threshold, self.swing_ticks)

    def reset(self) -> None:
        self._held = False
        self._track.clear()

    def on_selected(self) -> None:
        self.reset()  # the residual is this reverse's: the pose since the last one is unknown

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        v = -min(self.speed * max_speed, max_speed)
        if self.swing <= 0:
            return MotorCommand(v, v)
        ir = np.asarray(readings["ir"], dtype=float)
        residual = self._track.update(ir, np.asarray(readings["odometry"], dtype=float))
        total = float(ir.sum())
        static = residual is not None and abs(residual) <= self.swing_tol
        self._held = self._held or static
        swinging = self._held if self.swing_hold else static
        if not swinging or total <= 0:
            return MotorCommand(v, v)
        s = self.swing * max_speed * float(ir @ SENSOR_SIN) / total
        return MotorCommand(max(-max_speed, min(max_speed, v + s)), max(-max_speed, min(max_speed, v - s)))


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
