"""Every hook a bayesarb plugin can implement.

Each hook receives a ``register`` callback. Call it once per item::

    register(name, factory, **metadata)

``name`` is the name users type (lowercase letters, digits, ``-`` and ``_``);
``factory`` builds the item (usually the class). The host refuses a name another plugin
already registered, and records which plugin and distribution supplied each item, so
``bayesarb plugins`` and error messages can say so.
"""

from __future__ import annotations

from collections.abc import Callable

import pluggy

PROJECT = "bayesarb"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

Register = Callable[..., None]

__all__ = ["hookspec", "hookimpl", "PROJECT", "Register"]


@hookspec
def bayesarb_register_worlds(register: Register) -> None:
    """Register World factories.

    Called once when the plugin host loads. ``factory(scenario)`` receives a validated
    :class:`bayesarb.scenario.Scenario` and returns a :class:`bayesarb.interfaces.World`.
    """


@hookspec
def bayesarb_register_sensors(register: Register) -> None:
    """Register Sensor factories.

    Called once when the plugin host loads. ``factory(noise=..., **params)`` returns a
    :class:`bayesarb.interfaces.Sensor`; ``noise`` is a fraction of full scale.
    """


@hookspec
def bayesarb_register_engines(register: Register) -> None:
    """Register InferenceEngine factories.

    Called once when the plugin host loads. ``factory(model, **options)`` receives a
    :class:`bayesarb.bayesnet.BayesianNetwork`. Pass ``exact=False`` as metadata for an
    approximate engine.
    """


@hookspec
def bayesarb_register_dynamics(register: Register) -> None:
    """Register behavior-network dynamics.

    Called once when the plugin host loads. ``factory(spec)`` receives a
    :class:`bayesarb.behaviornet.BehaviorNetworkSpec` and returns a
    :class:`bayesarb.interfaces.BehaviorNetwork`.
    """


@hookspec
def bayesarb_register_behaviors(register: Register) -> None:
    """Register behaviors (the motor command a competence module issues).

    Called once when the plugin host loads. ``factory()`` returns a
    :class:`bayesarb.interfaces.Behavior`; behavior network files name it in
    ``modules[].behavior``.
    """


@hookspec
def bayesarb_register_perceptions(register: Register) -> None:
    """Register perceptions (readings and their history to propositions and evidence).

    Called once when the plugin host loads. ``factory(**params)`` returns a
    :class:`bayesarb.interfaces.Perception`.
    """


@hookspec
def bayesarb_register_motions(register: Register) -> None:
    """Register motions for moving obstacles (wanderers, scripted paths).

    Called once when the plugin host loads. ``factory(**params)`` returns a
    :class:`bayesarb.interfaces.Motion`; scenario files name it in
    ``moving_obstacles[].motion``.
    """


@hookspec
def bayesarb_register_arms(register: Register) -> None:
    """Register experiment arms (the controllers ``bayesarb compare --arms`` compares).

    Called once when the plugin host loads. ``factory(scenario, host)`` receives the
    validated :class:`bayesarb.scenario.Scenario` and the plugin host, and returns what
    runs an episode: an object with ``run(seed, trace=False, on_tick=None, truth=False)
    -> EpisodeResult`` and ``close()`` (usually a :class:`bayesarb.control.Controller`).
    """


def hook_kinds() -> dict[str, str]:
    """Map each hook name to the kind of item it registers."""
    return {
        "bayesarb_register_worlds": "world",
        "bayesarb_register_sensors": "sensor",
        "bayesarb_register_engines": "engine",
        "bayesarb_register_dynamics": "dynamics",
        "bayesarb_register_behaviors": "behavior",
        "bayesarb_register_perceptions": "perception",
        "bayesarb_register_motions": "motion",
        "bayesarb_register_arms": "arm",
    }


