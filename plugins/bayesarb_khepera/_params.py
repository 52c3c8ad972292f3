"""Build a kit item from user parameters with clear errors (unknown key, bad value)."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from bayesarb.errors import InputError, UnknownNameError

T = TypeVar("T")


def build(cls: Callable[..., T], kind: str, name: str, params: Mapping[str, Any]) -> T:
    """``cls(**params)``; an unknown key gets "did you mean", a bad value an InputError."""
    allowed = [p for p in inspect.signature(cls).parameters if p not in ("self", "args", "kwargs")]
    for key in params:
        if key not in allowed:
            raise UnknownNameError(f"parameter of {kind} '{name}'", str(key), allowed)
    try:
        return cls(**params)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{kind} '{name}': {exc}") from None
