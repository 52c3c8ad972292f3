"""The paper's arms and the reference arms that need no particular robot.

Registered arms (``bayesarb compare SCENARIO --arms ...``; ``docs/reproduction.md`` says
what each shows):

* ``baseline``: the scenario's behavior network alone, β ≡ 0 (the paper's baseline);
* ``proposed``: the same network biased by the scenario's Bayesian network (the paper's
  architecture);
* ``baseline-tiebreak``: the baseline with ties between equally activated modules broken
  by a fixed order instead of alternating (``maes-fixed-ties`` dynamics): the paper's
  description of its baseline, which "kept turning", read literally. It shows how much of
  the proposed arm's lead is only tie-breaking;
* ``oracle-bias``: the proposed architecture with β computed from the world's ground
  truth (the perception kit's ``truth``: the nearest obstacle's true position and motion
  as hard evidence) instead of the noisy sensors: the ceiling of what a better inference
  could reach with these behaviors and this Bayesian network.

* ``walls``: the proposed architecture with the paper's networks extended by the Khepera
  kit's ``wall_follow`` behavior (``bayesarb:walls_bn``, ``bayesarb:walls_bayes``) and
  the perception's ``light_blocked`` propositions: it follows a wall that stands between
  the robot and the light until the way is free (the Bug family's boundary mode). Its
  behavior parameters come from ``controller.behavior_params.wall_follow``, the rest of
  the scenario's controller (sensors, perception parameters) is kept.

The Khepera kit adds ``reactive`` (no networks at all).
"""

from __future__ import annotations

from typing import Any

from bayesarb.hookspecs import ArmRegister, hookimpl

__all__ = ["make_baseline", "make_proposed", "make_baseline_tiebreak", "make_oracle_bias", "make_walls",
           "bayesarb_register_arms"]


def _controller(scenario: Any, host: Any, arm: str, bias: str) -> Any:
    from bayesarb.control import Controller  # the control loop is imported when an arm is built

    return Controller(scenario, arm=arm, host=host, bias=bias)


def make_baseline(scenario: Any, host: Any) -> Any:
    """The ``baseline`` arm: the scenario's controller with β ≡ 0."""
    return _controller(scenario, host, "baseline", "off")


def make_proposed(scenario: Any, host: Any) -> Any:
    """The ``proposed`` arm: the scenario's controller with the Bayesian bias."""
    return _controller(scenario, host, "proposed", "bayes")


def make_baseline_tiebreak(scenario: Any, host: Any) -> Any:
    """The ``baseline-tiebreak`` arm: β ≡ 0 with the ``maes-fixed-ties`` dynamics."""
    return _controller(scenario.with_overrides(**{"controller.dynamics": "maes-fixed-ties"}), host,
                       "baseline-tiebreak", "off")


def make_oracle_bias(scenario: Any, host: Any) -> Any:
    """The ``oracle-bias`` arm: the scenario's Bayesian network on the ground truth."""
    return _controller(scenario, host, "oracle-bias", "oracle")


def make_walls(scenario: Any, host: Any) -> Any:
    """The ``walls`` arm: ``proposed`` with ``bayesarb:walls_bn`` and ``bayesarb:walls_bayes``
    (the paper's networks plus ``wall_follow``), the perception reporting ``light_blocked``."""
    from bayesarb_khepera.wall_arms import WALLS_BAYES, WALLS_BN, with_wall_following

    return _controller(with_wall_following(scenario, WALLS_BN, WALLS_BAYES), host, "walls", "bayes")


@hookimpl
def bayesarb_register_arms(register: ArmRegister) -> None:
    register("baseline", make_baseline, description="behavior network alone, β ≡ 0 (the paper's baseline)")
    register("proposed", make_proposed, description="behavior network biased by the Bayesian network (the paper's)")
    register("baseline-tiebreak", make_baseline_tiebreak,
             description="baseline with ties broken by a fixed order (maes-fixed-ties), not alternating")
    register("oracle-bias", make_oracle_bias,
             description="proposed with β inferred from the world's ground truth instead of the sensors")
    register("walls", make_walls,
             description="proposed with the paper's networks plus wall_follow (follows a wall blocking the light)")
