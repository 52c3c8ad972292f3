"""The pybullet world: the scenario's arena, obstacles and robots as Bullet bodies.

Registered as the world ``pybullet``. Importing this package is cheap: pybullet itself
is imported only when a world is built (:func:`create_world`), so ``bayesarb --help``
and ``bayesarb plugins`` stay fast and the C library's start-up banner never appears
unless the world is used (and then it is swallowed, see :mod:`._quiet`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import bayesarb
from bayesarb.hookspecs import WorldRegister

if TYPE_CHECKING:  # pragma: no cover - typing only
    from bayesarb.scenario import Scenario

    from .world import PybulletWorld

__all__ = ["create_world", "GUI_ENV"]

GUI_ENV = "BAYESARB_PYBULLET_GUI"


def create_world(scenario: "Scenario", gui: bool | None = None, host: Any = None, **options: Any) -> "PybulletWorld":
    """Build a :class:`~bayesarb_pybullet.world.PybulletWorld` (imports pybullet now);
    ``host`` is the plugin host its moving obstacles' motions come from."""
    from .world import PybulletWorld

    return PybulletWorld(scenario, gui=gui, host=host, **options)


@bayesarb.hookimpl
def bayesarb_register_worlds(register: WorldRegister) -> None:
    register(
        "pybullet",
        create_world,
        description="Bullet physics (pybullet): bodies, contact points and rayTestBatch sensors",
        gui_env=GUI_ENV,
    )
