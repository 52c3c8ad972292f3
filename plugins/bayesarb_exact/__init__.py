"""The built-in exact inference engine (``exact``): junction-tree message passing,
hand-written on numpy, compiled once per model and evidence pattern.

Registered through the ``bayesarb`` entry-point group like any third-party plugin. The
engine module is imported only when an engine is built, so loading the plugin host
stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import bayesarb

if TYPE_CHECKING:  # pragma: no cover - typing only
    from bayesarb.bayesnet import BayesianNetwork

    from .engine import ExactEngine

__all__ = ["make_engine", "bayesarb_register_engines"]


def make_engine(model: "BayesianNetwork", **options: Any) -> "ExactEngine":
    """Build an :class:`~bayesarb_exact.engine.ExactEngine` for ``model``."""
    from .engine import ExactEngine

    return ExactEngine(model, **options)


@bayesarb.hookimpl
def bayesarb_register_engines(register: Any) -> None:
    register("exact", make_engine, exact=True,
             description="junction tree on numpy, compiled per evidence pattern")
