"""Wall following added to an arm: the ``walls`` and ``motion-walls`` arms.

:func:`with_wall_following` changes a scenario's controller the one way both arms need:
the given behavior and Bayesian networks (ones that add ``wall_follow``, such as
``bayesarb:walls_bn``), and the perception reporting ``light_blocked`` and
``wall_follow`` as a ``previous_behavior``; everything else (the perception, its other
parameters, the engine, the sensors) is kept.

``motion-walls`` is the ``motion`` arm with wall following. It is composed, not copied:
the motion arm's own factory (:func:`~bayesarb_khepera.yielding.make_motion_arm`) builds
its controller, and the scenario that controller runs (its perception, engine and
perception parameters, whatever they are) gets wall following on top, with
``bayesarb:motion_walls_bn`` / ``bayesarb:motion_walls_bayes``, which extend the motion
model's networks (``extends: bayesarb:motion_bn`` with ``add_preconditions: {"*":
[light_free]}``, so a module the motion network gains is gated the same way).
"""

from __future__ import annotations

from typing import Any

__all__ = ["WALLS_BN", "WALLS_BAYES", "MOTION_WALLS_BN", "MOTION_WALLS_BAYES", "with_wall_following",
           "make_motion_walls_arm"]

WALLS_BN, WALLS_BAYES = "bayesarb:walls_bn", "bayesarb:walls_bayes"
MOTION_WALLS_BN, MOTION_WALLS_BAYES = "bayesarb:motion_walls_bn", "bayesarb:motion_walls_bayes"


def with_wall_following(scenario: Any, behavior_network: str, bayesian_network: str) -> Any:
    """``scenario`` with these networks and the perception's ``light_blocked`` on."""
    from bayesarb.resources import resolve_model_path

    params = dict(scenario.controller.perception_params or {})
    behaviors = list(params.get("behaviors", []))
    params["light_blocked"] = True
    params["behaviors"] = behaviors + ([] if "wall_follow" in behaviors else ["wall_follow"])
    return scenario.with_overrides(**{
        "controller.behavior_network": resolve_model_path(behavior_network),
        "controller.bayesian_network": resolve_model_path(bayesian_network),
        "controller.perception_params": params})


def make_motion_walls_arm(scenario: Any, host: Any) -> Any:
    """The ``motion-walls`` arm: the ``motion`` arm's controller with wall following."""
    from bayesarb.control import Controller

    from .yielding import make_motion_arm

    motion = make_motion_arm(scenario, host)
    try:
        variant = with_wall_following(motion.scenario, MOTION_WALLS_BN, MOTION_WALLS_BAYES)
        bias = motion.bias
    finally:
        motion.close()
    return Controller(variant, arm="motion-walls", host=host, bias=bias)
