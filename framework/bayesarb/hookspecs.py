"""Every hook a bayesarb plugin can implement.

Each hook receives a ``register`` callback. Call it once per item::

    register(name, factory, **metadata)

``name`` is the name users type (lowercase letters, digits, ``-`` and ``_``);
``factory`` builds the item (usually the class). The host refuses a name another plugin
already registered, and records which plugin and distribution supplied each item, so
``bayesarb plugins`` and error messages can say so.

Each hook's ``register`` has its own typed protocol (:class:`WorldRegister`,
:class:`EngineRegister`, ...) saying what the factory must build, so a type checker
catches a factory of the wrong kind::

    from bayesarb.hookspecs import BehaviorRegister, hookimpl

    @hookimpl
    def bayesarb_register_behaviors(register: BehaviorRegister) -> None:
        register("wait", Wait, description="stand still for a few ticks")

``bayesarb plugins --hooks`` lists every hook with its signature and what it is for.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Concatenate, Protocol

import pluggy

if TYPE_CHECKING:  # pragma: no cover - typing only; keeps importing the hooks cheap
    from .bayesnet import BayesianNetwork
    from .behaviornet import BehaviorNetworkSpec
    from .interfaces import Behavior, BehaviorNetwork, InferenceEngine, Motion, Perception, Sensor, World
    from .scenario import Scenario

PROJECT = "bayesarb"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

#: the untyped callback every hook receives (each hook's protocol below is a precise version)
Register = Callable[..., None]

__all__ = [
    "hookspec",
    "hookimpl",
    "PROJECT",
    "Register",
    "WorldRegister",
    "SensorRegister",
    "EngineRegister",
    "DynamicsRegister",
    "BehaviorRegister",
    "PerceptionRegister",
    "MotionRegister",
    "ArmRegister",
    "hook_kinds",
    "hook_reference",
]


class WorldRegister(Protocol):
    """``register(name, factory, **metadata)`` for worlds: ``factory(scenario) -> World``."""

    # a factory with a parameter named ``host`` is called ``factory(scenario, host=host)``
    # with the plugin host the run was built with (where it resolves the motions)

    def __call__(self, name: str, factory: Callable[[Scenario], World], /, **metadata: Any) -> None: ...


class SensorRegister(Protocol):
    """``register(name, factory, **metadata)`` for sensors: ``factory(noise=..., **params) -> Sensor``."""

    def __call__(self, name: str, factory: Callable[..., Sensor], /, **metadata: Any) -> None: ...


class EngineRegister(Protocol):
    """``register(name, factory, **metadata)`` for engines: ``factory(model, **options) -> InferenceEngine``."""

    def __call__(self, name: str, factory: Callable[Concatenate[BayesianNetwork, ...], InferenceEngine], /,
                 **metadata: Any) -> None: ...


class DynamicsRegister(Protocol):
    """``register(name, factory, **metadata)`` for dynamics: ``factory(spec) -> BehaviorNetwork``."""

    def __call__(self, name: str, factory: Callable[[BehaviorNetworkSpec], BehaviorNetwork], /,
                 **metadata: Any) -> None: ...


class BehaviorRegister(Protocol):
    """``register(name, factory, **metadata)`` for behaviors: ``factory(**params) -> Behavior``."""

    def __call__(self, name: str, factory: Callable[..., Behavior], /, **metadata: Any) -> None: ...


class PerceptionRegister(Protocol):
    """``register(name, factory, **metadata)`` for perceptions: ``factory(**params) -> Perception``."""

    def __call__(self, name: str, factory: Callable[..., Perception], /, **metadata: Any) -> None: ...


class MotionRegister(Protocol):
    """``register(name, factory, **metadata)`` for motions: ``factory(speed=..., **params) -> Motion``."""

    def __call__(self, name: str, factory: Callable[..., Motion], /, **metadata: Any) -> None: ...


class ArmRegister(Protocol):
    """``register(name, factory, **metadata)`` for arms: ``factory(scenario, host) -> controller``."""

    def __call__(self, name: str, factory: Callable[[Scenario, Any], Any], /, **metadata: Any) -> None: ...


@hookspec
def bayesarb_register_worlds(register: WorldRegister) -> None:
    """Register World factories.

    Called once when the plugin host loads. ``factory(scenario)`` receives a validated
    :class:`bayesarb.scenario.Scenario` (and ``host=``, the run's plugin host, when it has
    a ``host`` parameter) and returns a :class:`bayesarb.interfaces.World`, which reports
    contacts; :mod:`bayesarb.episode` decides when the episode ends.
    """


@hookspec
def bayesarb_register_sensors(register: SensorRegister) -> None:
    """Register Sensor factories.

    Called once when the plugin host loads. ``factory(noise=..., **params)`` returns a
    :class:`bayesarb.interfaces.Sensor`; ``noise`` is a fraction of full scale.
    """


@hookspec
def bayesarb_register_engines(register: EngineRegister) -> None:
    """Register InferenceEngine factories.

    Called once when the plugin host loads. ``factory(model, **options)`` receives a
    :class:`bayesarb.bayesnet.BayesianNetwork`. Pass ``exact=False`` as metadata for an
    approximate engine.
    """


@hookspec
def bayesarb_register_dynamics(register: DynamicsRegister) -> None:
    """Register behavior-network dynamics.

    Called once when the plugin host loads. ``factory(spec)`` receives a
    :class:`bayesarb.behaviornet.BehaviorNetworkSpec` and returns a
    :class:`bayesarb.interfaces.BehaviorNetwork`.
    """


@hookspec
def bayesarb_register_behaviors(register: BehaviorRegister) -> None:
    """Register behaviors (the motor command a competence module issues).

    Called once when the plugin host loads. ``factory(**params)`` returns a
    :class:`bayesarb.interfaces.Behavior`; behavior network files name it in
    ``modules[].behavior``.
    """


@hookspec
def bayesarb_register_perceptions(register: PerceptionRegister) -> None:
    """Register perceptions (readings and their history to propositions and evidence).

    Called once when the plugin host loads. ``factory(**params)`` returns a
    :class:`bayesarb.interfaces.Perception`.
    """


@hookspec
def bayesarb_register_motions(register: MotionRegister) -> None:
    """Register motions for moving obstacles (wanderers, scripted paths).

    Called once when the plugin host loads. ``factory(**params)`` returns a
    :class:`bayesarb.interfaces.Motion`; scenario files name it in
    ``moving_obstacles[].motion``.
    """


@hookspec
def bayesarb_register_arms(register: ArmRegister) -> None:
    """Register experiment arms (the controllers ``bayesarb compare --arms`` compares).

    Called once when the plugin host loads. ``factory(scenario, host)`` receives the
    validated :class:`bayesarb.scenario.Scenario` and the plugin host, and returns what
    runs an episode: an object with ``run(seed, trace=False, on_tick=None, truth=False)
    -> EpisodeResult`` and ``close()`` (usually a :class:`bayesarb.control.Controller`).
    """


# hook -> (the kind of item it registers, its register protocol). A new hook is a
# @hookspec function above, its protocol, and one line here.
_HOOKS: dict[str, tuple[str, str]] = {
    "bayesarb_register_worlds": ("world", "WorldRegister"),
    "bayesarb_register_sensors": ("sensor", "SensorRegister"),
    "bayesarb_register_engines": ("engine", "EngineRegister"),
    "bayesarb_register_dynamics": ("dynamics", "DynamicsRegister"),
    "bayesarb_register_behaviors": ("behavior", "BehaviorRegister"),
    "bayesarb_register_perceptions": ("perception", "PerceptionRegister"),
    "bayesarb_register_motions": ("motion", "MotionRegister"),
    "bayesarb_register_arms": ("arm", "ArmRegister"),
}


def hook_kinds() -> dict[str, str]:
    """Map each hook name to the kind of item it registers."""
    return {hook: kind for hook, (kind, _) in _HOOKS.items()}


def hook_reference() -> list[dict[str, str]]:
    """Every hook: ``{"hook", "kind", "signature", "doc", "register", "factory"}`` (what
    ``bayesarb plugins --hooks`` prints). ``doc`` is the docstring's first line;
    ``factory`` what the registered factory is called with and returns."""
    out = []
    for hook, (kind, protocol) in _HOOKS.items():
        fn = globals()[hook]
        doc = inspect.getdoc(fn) or ""
        proto_doc = inspect.getdoc(globals()[protocol]) or ""
        factory = proto_doc.split(": ", 1)[1].rstrip(".`").strip("`") if ": " in proto_doc else ""
        out.append({
            "hook": hook,
            "kind": kind,
            "signature": f"{hook}{inspect.signature(fn)}".replace("'", ""),  # postponed annotations are strings
            "doc": doc.splitlines()[0] if doc else "",
            "register": f"bayesarb.hookspecs.{protocol}",
            "factory": factory,
        })
    return out
