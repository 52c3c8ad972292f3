"""The built-in exact inference engine (``exact``): the network polynomial compiled into
a small arithmetic circuit per evidence pattern (forward for P(evidence), backward for
every marginal), with junction-tree message passing as its fallback; hand-written on
numpy, compiled once per model and evidence pattern.

Registered through the ``bayesarb`` entry-point group like any third-party plugin. The
engine module is imported only when an engine is built, so loading the plugin host
stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import bayesarb
from bayesarb.hookspecs import EngineRegister

if TYPE_CHECKING:  # pragma: no cover - typing only
    from bayesarb.bayesnet import BayesianNetwork

    from .engine import ExactEngine

__all__ = ["make_engine", "bayesarb_register_engines"]


def make_engine(model: "BayesianNetwork", **options: Any) -> "ExactEngine":
    """Build an :class:`~bayesarb_exact.engine.ExactEngine` for ``model``."""
    from .engine import ExactEngine

    return ExactEngine(model, **options)


@bayesarb.hookimpl
def bayesarb_register_engines(register: EngineRegister) -> None:
    register("exact", make_engine, exact=True,
             description="compiled network polynomial per evidence pattern, junction tree fallback; numpy")
