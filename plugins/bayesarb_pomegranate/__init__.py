"""The ``pomegranate`` inference engine: loopy belief propagation through pomegranate 1.x.

This engine is **approximate**: pomegranate runs the sum-product algorithm on a factor
graph, which is exact on polytrees and approximate on networks with loops. It registers
with ``exact=False``.

Importing this package is cheap: torch and pomegranate are imported the first time an
engine answers a query (see :mod:`bayesarb_pomegranate.engine`).
"""

from __future__ import annotations

from typing import Any

from bayesarb.hookspecs import EngineRegister, hookimpl

__all__ = ["bayesarb_register_engines", "create_engine"]


def create_engine(model: Any, **options: Any) -> Any:
    """Build a :class:`~bayesarb_pomegranate.engine.PomegranateEngine` (the registered factory)."""
    from .engine import PomegranateEngine

    return PomegranateEngine(model, **options)


@hookimpl
def bayesarb_register_engines(register: EngineRegister) -> None:
    register(
        "pomegranate",
        create_engine,
        exact=False,
        algorithm="loopy belief propagation (pomegranate 1.x factor graph)",
        options="max_iter, tol, max_batch",
    )
