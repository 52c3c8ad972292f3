"""Public conformance checks for plugin authors (in the manner of Gymnasium's ``check_env``).

One per kind of item: ``check_world``, ``check_engine``, ``check_behavior_network``,
``check_behavior``, ``check_sensor``, ``check_perception``, ``check_motion``. They are imported lazily, so
``import bayesarb.testing`` stays cheap and a check whose module is absent does not
break the others.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["check_world", "check_engine", "check_behavior_network", "check_behavior", "check_sensor",
           "check_perception", "check_motion"]

_WHERE = {
    "check_world": "world",
    "check_engine": "engine",
    "check_behavior_network": "behaviornet",
    "EngineReport": "engine",
    "brute_force_posteriors": "engine",
    "check_behavior": "items",
    "check_sensor": "items",
    "check_perception": "items",
    "check_motion": "items",
    "PenWorld": "items",
}


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'bayesarb.testing' has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
