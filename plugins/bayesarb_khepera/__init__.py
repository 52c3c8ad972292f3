"""The Khepera II robot kit: sensors, behaviors, obstacle motions and a perception.

Registered items (``docs/robot-kit.md`` describes each):

* sensors ``ir`` (eight IR proximity sensors, 0..1023, range 50 mm) and ``light``
  (eight ambient light sensors, 0..1023, larger = brighter);
* behaviors ``go_straight``, ``turn_left``, ``turn_right``, ``follow_light``,
  ``wall_follow`` (the Bug family's boundary following) and ``reactive`` (a whole
  Braitenberg controller);
* motions ``wander``, ``waypoints``, ``straight``, ``still`` for moving obstacles;
* perception ``khepera`` (propositions and evidence; its node contract is
  :data:`bayesarb_khepera.perception.EVIDENCE_NODES`), with its ground truth
  :class:`bayesarb_khepera.truth.TruthTracker` (the true situation in the same terms).

* the arm ``reactive``: the ``reactive`` behavior driving alone, no networks (the
  reference a robotics reader expects beside the paper's arms); the arm ``motion`` (the
  motion-aware model with ``wall_follow`` and ``evade``, :mod:`bayesarb_khepera.evading`),
  ``motion-noevade`` (without ``evade``, :mod:`bayesarb_khepera.wall_arms`) and
  ``motion-nowalls`` (without either), for ablation;
* perception ``khepera-evade`` and behavior ``evade``: a particle filter of the bodies
  the IR sensors see (:mod:`bayesarb_khepera.tracking`) and the escape it predicts.

Everything here needs numpy only.
"""

from __future__ import annotations

from typing import Any

from bayesarb.hookspecs import (ArmRegister, BehaviorRegister, MotionRegister, PerceptionRegister, SensorRegister,
                                hookimpl)
from bayesarb.interfaces import Behavior

from ._params import build
from .behaviors import FollowLight, GoStraight, Reactive, TurnLeft, TurnRight
from .evading import Evade, make_evading_perception, make_motion_arm
from .motion_perception import MotionPerception, make_motion_perception
from .motions import Still, Straight, Waypoints, Wander, make_motion
from .perception import EVIDENCE_NODES, PROPOSITIONS, KheperaPerception, make_perception
from .odometry import ODOMETRY_FULL_SCALE, OdometrySensor, make_odometry
from .sensors import SENSOR_ANGLES_DEG, IRSensor, LightSensor, ir_response, make_ir, make_light
from .wall_arms import make_motion_noevade_arm
from .wall_follow import WallFollow
from .yielding import BackAway, Wait, make_motion_nowalls_arm
from .truth import Situation, TruthTracker, situation, situation_states

__all__ = [
    "EVIDENCE_NODES",
    "PROPOSITIONS",
    "SENSOR_ANGLES_DEG",
    "IRSensor",
    "LightSensor",
    "ir_response",
    "GoStraight",
    "TurnLeft",
    "TurnRight",
    "FollowLight",
    "Reactive",
    "WallFollow",
    "Wander",
    "Waypoints",
    "Straight",
    "Still",
    "KheperaPerception",
    "Situation",
    "TruthTracker",
    "situation",
    "situation_states",
    "bayesarb_register_sensors",
    "bayesarb_register_behaviors",
    "bayesarb_register_motions",
    "bayesarb_register_perceptions",
    "bayesarb_register_arms",
]


@hookimpl
def bayesarb_register_sensors(register: SensorRegister) -> None:
    register("ir", make_ir, size=8, full_scale=1023.0, description="Khepera II IR proximity, 0..1023, 50 mm")
    register("light", make_light, size=8, full_scale=1023.0, description="ambient light, 0..1023, larger = brighter")
    register("odometry", make_odometry, size=3, full_scale=ODOMETRY_FULL_SCALE,
             description="the robot's pose from its wheel encoders, [x, y, heading]")


def _behavior_factory(cls: type[Behavior]) -> Any:
    """A factory that checks parameter names ("did you mean"), types and ranges."""

    def factory(**params: Any) -> Any:
        return build(cls, "behavior", cls.name, params)

    factory.__doc__ = cls.__doc__
    return factory


@hookimpl
def bayesarb_register_behaviors(register: BehaviorRegister) -> None:
    for cls in (GoStraight, TurnLeft, TurnRight, FollowLight, WallFollow, Reactive, Wait, BackAway, Evade):
        register(cls.name, _behavior_factory(cls), description=(cls.__doc__ or "").strip().splitlines()[0])


@hookimpl
def bayesarb_register_motions(register: MotionRegister) -> None:
    for cls in (Wander, Waypoints, Straight, Still):
        register(cls.name, make_motion(cls, cls.name), description=(cls.__doc__ or "").strip().splitlines()[0])


@hookimpl
def bayesarb_register_perceptions(register: PerceptionRegister) -> None:
    register("khepera", make_perception, sensors="ir,light", truth=TruthTracker,
             # what the core reports on in the kit's terms (bayesarb.kit.RobotTerms)
             avoidance_behaviors="turn_left,turn_right", obstacle_near_proposition="near_obstacle",
             behavior_codes="go_straight,turn_left,turn_right,follow_light",
             description="IR/light to propositions and Bayesian evidence (EVIDENCE_NODES)")
    register("khepera-motion", make_motion_perception, sensors="ir,light,odometry", truth=TruthTracker,
             description="khepera plus motion_seen: IR sightings placed in the world by odometry")
    register("khepera-evade", make_evading_perception, sensors="ir,light,odometry", truth=TruthTracker,
             description="khepera-motion plus a particle filter of the bodies seen: contact_predicted and an "
                         "escape command for evade")


def make_reactive_arm(scenario: Any, host: Any) -> Any:
    """The ``reactive`` arm: the ``reactive`` behavior commands every tick, no networks;
    its parameters come from ``controller.behavior_params.reactive``."""
    from bayesarb.control import Controller

    return Controller(scenario, arm="reactive", host=host, bias="off", drive="reactive")


@hookimpl
def bayesarb_register_arms(register: ArmRegister) -> None:
    register("reactive", make_reactive_arm,
             description="Braitenberg avoidance plus light following, no networks")
    register("motion", make_motion_arm,
             description="motion-aware model: khepera-evade perception (khepera-motion plus a particle filter), "
                         "temporal network, back_away, wall_follow, evade (docs/models.md)")
    register("motion-noevade", make_motion_noevade_arm,
             description="the motion arm without evade (its ablation; docs/models.md)")
    register("motion-nowalls", make_motion_nowalls_arm,
             description="the motion arm without evade and wall_follow (ablation; docs/models.md)")
