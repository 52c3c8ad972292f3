"""The ``kinematic`` world: a 2D arena with walls, cylinders, disc robots on a
differential drive, exact swept collision detection and a goal light.

See :mod:`bayesarb_kinematic.world` for the model and ``docs/robot-kit.md`` for how the
Khepera kit senses it.
"""

from __future__ import annotations


from bayesarb.hookspecs import WorldRegister, hookimpl

from .world import KinematicWorld

__all__ = ["KinematicWorld", "bayesarb_register_worlds"]


@hookimpl
def bayesarb_register_worlds(register: WorldRegister) -> None:
    register(
        "kinematic",
        KinematicWorld,
        description="2D arena: walls, cylinders, disc robots, exact swept collisions, goal light",
        ray_keywords="include_robots",
    )
