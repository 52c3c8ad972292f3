"""bayesarb-backoff: an example third-party bayesarb plugin.

It registers, through the ``bayesarb`` entry-point group only:

* behavior ``back_off`` -- reverse while turning away from the side of the contact;
* sensor ``bumper`` -- two short-reach front bumpers (left, right), 0 or 1;
* perception ``khepera-bumper`` -- the Khepera kit's ``khepera`` perception plus the
  proposition ``bumped`` (either bumper pressed) and ``bumped_left``/``bumped_right``.

Importing this module is cheap (numpy only); the items are built when a scenario uses them.
"""

from __future__ import annotations


import bayesarb
from bayesarb.hookspecs import BehaviorRegister, PerceptionRegister, SensorRegister

from .behaviors import BackOff
from .perception import BumperPerception
from .sensors import BumperSensor

__all__ = ["BackOff", "BumperSensor", "BumperPerception", "bayesarb_register_behaviors",
           "bayesarb_register_sensors", "bayesarb_register_perceptions"]


@bayesarb.hookimpl
def bayesarb_register_behaviors(register: BehaviorRegister) -> None:
    register("back_off", BackOff, description="reverse and turn away from the contact")


@bayesarb.hookimpl
def bayesarb_register_sensors(register: SensorRegister) -> None:
    register("bumper", BumperSensor, size=2, full_scale=1.0, description="two front bumpers, 0 or 1")


@bayesarb.hookimpl
def bayesarb_register_perceptions(register: PerceptionRegister) -> None:
    register("khepera-bumper", BumperPerception, sensors="ir,light,bumper",
             description="the khepera perception plus bumped / bumped_left / bumped_right")
