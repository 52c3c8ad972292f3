"""Wall following added to an arm: the ``walls`` and ``motion-noevade`` arms.

:func:`with_wall_following` changes a scenario's controller the one way both arms need:
the given behavior and Bayesian networks (ones that add ``wall_follow``, such as
``bayesarb:walls_bn``), and the perception reporting ``light_blocked`` and
``wall_follow`` as a ``previous_behavior``, and π scaled by ``(n - 1) / n`` so that the
idle ``wall_follow`` leaves the other modules' activations as in the network without it;
everything else (the perception, its other parameters, the engine, the sensors) is kept.

``motion-noevade`` is the motion-aware model with wall following (and the ``motion`` arm
is that plus ``evade``, :mod:`bayesarb_khepera.evading`). It is composed, not copied:
the model's own scenario (:func:`~bayesarb_khepera.yielding.motion_scenario`, which
``motion-nowalls`` runs alone: its perception, engine and perception parameters,
whatever they are) gets wall following on top, with
``bayesarb:motion_walls_bn`` / ``bayesarb:motion_walls_bayes``, which extend the motion
model's networks (``extends: bayesarb:motion_bn`` plus the ``wall_follow`` module, so a
module the motion network gains is there too; it is gated while the way is blocked as
long as it needs ``nothing`` or ``near_obstacle``, which ``light_blocked`` replaces).
"""

from __future__ import annotations

from typing import Any

__all__ = ["WALLS_BN", "WALLS_BAYES", "MOTION_WALLS_BN", "MOTION_WALLS_BAYES", "with_wall_following",
           "make_motion_noevade_arm"]

WALLS_BN, WALLS_BAYES = "bayesarb:walls_bn", "bayesarb:walls_bayes"
MOTION_WALLS_BN, MOTION_WALLS_BAYES = "bayesarb:motion_walls_bn", "bayesarb:motion_walls_bayes"


def with_wall_following(scenario: Any, behavior_network: str, bayesian_network: str, idle: int = 1) -> Any:
    """``scenario`` with these networks, the perception's ``light_blocked`` on, and the
    network's mean activation π scaled by ``(n - idle) / n`` for its ``n`` modules: the
    ``maes`` dynamics rescale the activations to mean π over every module, and
    ``wall_follow`` (one module, idle at 0 while the way is free; ``idle`` counts it and
    any other such module, ``evade``) must not change the others' scale — with it, the
    other modules run as in the network without it."""
    from bayesarb.behaviornet import load_behavior_network
    from bayesarb.resources import resolve_model_path

    ctrl = scenario.controller
    params = dict(ctrl.perception_params or {})
    behaviors = list(params.get("behaviors", []))
    params["light_blocked"] = True
    params["behaviors"] = behaviors + ([] if "wall_follow" in behaviors else ["wall_follow"])
    path = resolve_model_path(behavior_network)
    spec = load_behavior_network(path)
    n = len(spec.modules)
    pi = float(ctrl.parameters.get("pi", spec.parameters.pi))
    return scenario.with_overrides(**{
        "controller.behavior_network": path,
        "controller.bayesian_network": resolve_model_path(bayesian_network),
        "controller.perception_params": params,
        "controller.parameters": {**ctrl.parameters, "pi": pi * (n - idle) / n}})


def make_motion_noevade_arm(scenario: Any, host: Any) -> Any:
    """The ``motion-noevade`` arm: the motion-aware model (``motion-nowalls``) with wall
    following, without ``evade`` (the ``motion`` arm's ablation,
    :func:`bayesarb_khepera.evading.make_motion_arm`)."""
    from bayesarb.control import Controller

    from .yielding import motion_scenario

    variant = with_wall_following(motion_scenario(scenario), MOTION_WALLS_BN, MOTION_WALLS_BAYES)
    return Controller(variant, arm="motion-noevade", host=host, bias="bayes")
