"""Evading a robot that closes in: the ``khepera-evade`` perception, the ``evade``
behavior and the ``motion`` arm (the motion-aware model with wall following and
``evade``; ``motion-noevade`` is the same without ``evade``).

The ``khepera-evade`` perception is ``khepera-motion`` plus a particle filter of the
bodies the IR sensors see (:class:`~bayesarb_khepera.tracking.ParticleTracker`, placed
with the odometry). Every tick it predicts the next ``horizon`` seconds: the robot under
the command it runs (the one sent the tick before, or, while it evades, the last one it
sent before evading: what the rest of the network would do) and each tracked body that
moves (three ticks old at least, faster than ``moving_step`` per tick, and more than
``flank_deg`` off the heading) at its filtered velocity. When the predicted gap to one
falls below ``margin`` and one of the nine candidate commands (full speed ahead and
back, a stop, two spins, four arcs; ahead only with the front sensors below the near
threshold, back only with the rear ones) keeps a larger gap
(:func:`~bayesarb_khepera.tracking.escape`), it reports ``contact_predicted`` in the
place of ``nothing``, ``near_obstacle`` and ``light_blocked`` — so the ``evade`` module,
whose precondition it is, is the one module that can run, as ``wall_follow`` is while
the way is blocked — and hands the chosen command on in the percept's estimates
(``estimates["evade"]``). Otherwise it reports ``no_contact``.

The ``evade`` behavior issues that command (it reads the percept:
:attr:`~bayesarb.interfaces.Behavior.receives_percept`); without one it stops.

The filter draws its random numbers from a generator seeded with ``tracking_seed`` at
every episode start: the same readings give the same estimates.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand, Percept

from ._params import build, in_range
from .motion_perception import _REAR, MotionPerception
from .tracking import ParticleTracker, escape, moving_tracks

__all__ = ["Evade", "EvadingPerception", "make_evading_perception", "make_motion_arm",
           "MOTION_EVADE_BN", "MOTION_EVADE_BAYES", "CONTACT", "NO_CONTACT"]

CONTACT, NO_CONTACT = "contact_predicted", "no_contact"
MOTION_EVADE_BN, MOTION_EVADE_BAYES = "bayesarb:motion_evade_bn", "bayesarb:motion_evade_bayes"
#: the nine candidate commands, as fractions of the robot's top speed (left, right)
_CANDIDATES = ((1.0, 1.0), (-1.0, -1.0), (0.0, 0.0), (-0.5, 0.5), (0.5, -0.5), (1.0, 0.3), (0.3, 1.0),
               (-1.0, -0.3), (-0.3, -1.0))


class Evade(Behavior):
    """Issue the escape command the ``khepera-evade`` perception chose this tick (its
    percept's ``estimates["evade"]``); stop when there is none."""

    name = "evade"
    preconditions = (CONTACT,)
    add = (NO_CONTACT,)
    delete = ()
    receives_percept = True

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float,
                percept: Percept | None = None) -> MotorCommand:
        chosen = None if percept is None else percept.estimates.get("evade")
        if chosen is None:
            return MotorCommand(0.0, 0.0)
        left, right = chosen
        return MotorCommand(max(-max_speed, min(max_speed, left)), max(-max_speed, min(max_speed, right)))


class EvadingPerception(MotionPerception):
    """``khepera-motion`` plus ``contact_predicted`` / ``no_contact`` and the escape
    command (see the module docstring).

    Args (besides ``khepera-motion``'s):
        arena: the pen's width and height in metres (the filter keeps bodies inside, and
            the walls explain what the sensors see of them); the ``motion`` arm sets
            it from the scenario.
        walls: inner walls as ``[ax, ay, bx, by]`` segments (default none).
        max_speed: the robot's top wheel speed (m/s, default 0.1), which the candidates
            are fractions of.
        wheel_distance: metres between the wheels (default 0.053).
        control_step: seconds per tick (default 0.1).
        horizon: seconds predicted (default 1.0).
        margin: metres of predicted gap below which it evades (default 0.01).
        flank_deg: bodies within this many degrees of the heading are left to the rest
            of the model (default 45: ``back_away`` and the paper's turns meet those).
        particles: per tracked body (default 500).
        tracking_seed: the filter's random seed at every episode start (default 0).
        tracking: run the filter and the prediction (default true). The filter's
            sensor model is the IR sensors' default, two rays in ±15° per sensor; the
            ``motion`` arm sets it false when the scenario's ``ir`` sensor is set up
            otherwise (cone sensing, other rays), and the perception then reports
            ``no_contact`` on every tick: ``evade`` never runs.
    """

    name = "khepera-evade"
    receives_command = True

    def __init__(self, *, arena: Sequence[float] = (1.0, 1.0), walls: Sequence[Sequence[float]] = (),
                 max_speed: float = 0.1, wheel_distance: float = 0.053, control_step: float = 0.1,
                 horizon: float = 1.0, margin: float = 0.01, flank_deg: float = 45.0, particles: int = 500,
                 tracking_seed: int = 0, tracking: bool = True, **params: Any) -> None:
        super().__init__(**params)
        size = [float(v) for v in arena]
        if len(size) != 2 or not all(0.0 < v <= 1000.0 for v in size):
            raise ValueError(f"arena must be [width, height] in metres, got {arena!r}")
        self.arena = (size[0], size[1])
        segments = [[float(v) for v in w] for w in walls]
        if any(len(w) != 4 for w in segments):
            raise ValueError(f"walls must be [ax, ay, bx, by] segments, got {walls!r}")
        w, h = self.arena
        self.walls = np.array([[0.0, 0.0, w, 0.0], [w, 0.0, w, h], [w, h, 0.0, h], [0.0, h, 0.0, 0.0], *segments])
        self.max_speed = float(in_range("max_speed", max_speed, 0, 100, lo_open=True))
        self.wheel_distance = float(in_range("wheel_distance", wheel_distance, 0, 10, lo_open=True))
        self.control_step = float(in_range("control_step", control_step, 0, 10, lo_open=True))
        self.horizon = float(in_range("horizon", horizon, 0, 10, lo_open=True))
        self.margin = float(in_range("margin", margin, -1, 1))
        self.flank = math.radians(float(in_range("flank_deg", flank_deg, 0, 180)))
        self.particles = int(in_range("particles", particles, 10, 100_000))
        self.tracking_seed = int(in_range("tracking_seed", tracking_seed, 0, 2**63 - 1))
        if not isinstance(tracking, bool):
            raise ValueError(f"tracking must be true or false, got {tracking!r}")
        self.tracking = tracking
        self.propositions = (*self.propositions, CONTACT, NO_CONTACT) if self.propositions is not None else None
        self._steps = max(1, int(round(self.horizon / self.control_step)))
        self._candidates = [(a * self.max_speed, b * self.max_speed) for a, b in _CANDIDATES]
        self._tracker = self._new_tracker()
        self._intended = (0.0, 0.0)

    def _new_tracker(self) -> ParticleTracker:
        return ParticleTracker(self.body_radius, self.obstacle_radius, self.presence_threshold, self.control_step,
                               self.arena[0], self.arena[1], self.walls, np.random.default_rng(self.tracking_seed),
                               n=self.particles)

    def reset(self) -> None:
        super().reset()
        self._tracker = self._new_tracker()
        self._intended = (0.0, 0.0)

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None,
                 command: MotorCommand | None = None) -> Percept:
        percept = super().perceive(readings, previous_behavior)
        if not self.tracking:
            return Percept(percept.propositions | {NO_CONTACT}, percept.evidence)
        ir = np.asarray(readings["ir"], dtype=float)
        odometry = np.asarray(readings["odometry"], dtype=float)
        x, y, h = (float(v) for v in odometry)
        if previous_behavior != Evade.name and command is not None:
            self._intended = (float(command.left), float(command.right))
        others = moving_tracks(self._tracker.update(ir, odometry), x, y, h, self.control_step, self.moving_step,
                               self.flank)
        chosen = None
        if others:
            chosen = escape(self._intended, x, y, h, others, self._candidates, axle=self.wheel_distance,
                            steps=self._steps, dt=self.control_step, contact=self.body_radius + self.obstacle_radius,
                            margin=self.margin, front_clear=bool(ir[self.near_sensors].max() < self.near_threshold),
                            rear_clear=bool(ir[_REAR].max() < self.near_threshold))
        props = set(percept.propositions)
        if chosen is None:
            props.add(NO_CONTACT)
            return Percept(frozenset(props), percept.evidence)
        props.difference_update(("nothing", "near_obstacle", "light_blocked"))
        props.add(CONTACT)
        return Percept(frozenset(props), percept.evidence, {"evade": chosen})


def make_evading_perception(**params: Any) -> EvadingPerception:
    """The registered ``khepera-evade`` factory: checks parameter names and values."""
    return build(EvadingPerception, "perception", "khepera-evade", params)


def make_motion_arm(scenario: Any, host: Any) -> Any:
    """The ``motion`` arm: ``motion-noevade`` (the motion-aware model with wall following)
    with the ``khepera-evade`` perception, told the pen, the robot's wheels and the
    control step from the scenario, and the ``evade`` module
    (``bayesarb:motion_evade_bn`` / ``bayesarb:motion_evade_bayes``). While ``evade``
    does not run, it runs ``motion-noevade`` tick for tick."""
    from bayesarb.control import Controller

    from .wall_arms import with_wall_following
    from .yielding import motion_scenario

    base = motion_scenario(scenario)
    ctrl = base.controller
    params = dict(ctrl.perception_params or {})
    params["behaviors"] = [*params.get("behaviors", []), "evade"]
    ir = scenario.sensors.get("ir")
    ir_params = dict(ir.params) if ir is not None else {}
    # the filter models the IR sensors' default rays; set up otherwise, the arm does not evade
    modelled = not ir_params.get("cone", False) and int(ir_params.get("rays", 2)) == 2 and \
        float(ir_params.get("aperture_deg", 15.0)) == 15.0
    params.update(tracking=modelled, arena=[float(scenario.arena.width), float(scenario.arena.height)],
                  walls=[[a[0], a[1], b[0], b[1]] for a, b in scenario.arena.walls],
                  max_speed=float(scenario.robot.max_speed), wheel_distance=float(scenario.robot.wheel_distance),
                  control_step=float(scenario.control_step))
    base = base.with_overrides(**{"controller.perception": "khepera-evade", "controller.perception_params": params})
    variant = with_wall_following(base, MOTION_EVADE_BN, MOTION_EVADE_BAYES, idle=2)
    return Controller(variant, arm="motion", host=host, bias="bayes")
