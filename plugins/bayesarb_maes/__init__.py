"""Built-in behavior-network dynamics: ``maes`` (Maes 1989 as DESIGN §4 writes it, plus
the paper's bias β), ``maes-fixed-ties`` (the same with ties always broken the same way,
for the ``baseline-tiebreak`` arm) and ``min-cho`` (the paper's equations 1–5 read literally).

The numerical code (numpy) is imported only when a network is built, so
loading this plugin at start-up costs nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import bayesarb
from bayesarb.hookspecs import DynamicsRegister

if TYPE_CHECKING:  # pragma: no cover - typing only
    from bayesarb.behaviornet import BehaviorNetworkSpec
    from bayesarb.interfaces import BehaviorNetwork

__all__ = ["make_maes", "make_maes_fixed_ties", "make_min_cho", "bayesarb_register_dynamics"]


def make_maes(spec: "BehaviorNetworkSpec") -> "BehaviorNetwork":
    """Build the ``maes`` dynamics for ``spec``."""
    from .dynamics import MaesNetwork

    return MaesNetwork(spec)


def make_maes_fixed_ties(spec: "BehaviorNetworkSpec") -> "BehaviorNetwork":
    """Build the ``maes-fixed-ties`` dynamics for ``spec``."""
    from .tiebreak import FixedTieMaesNetwork

    return FixedTieMaesNetwork(spec)


def make_min_cho(spec: "BehaviorNetworkSpec") -> "BehaviorNetwork":
    """Build the ``min-cho`` dynamics for ``spec``."""
    from .dynamics import MinChoNetwork

    return MinChoNetwork(spec)


@bayesarb.hookimpl
def bayesarb_register_dynamics(register: DynamicsRegister) -> None:
    register("maes", make_maes,
             description="Maes 1989 spreading activation with decay to mean π, plus the paper's β")
    register("maes-fixed-ties", make_maes_fixed_ties,
             description="maes with the modules tied with the winner reset too: ties always go the same way")
    register("min-cho", make_min_cho,
             description="Min & Cho equations 1-5 read literally: α = D + β from link indicators")
