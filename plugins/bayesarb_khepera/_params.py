"""Build a kit item from user parameters with clear errors (unknown key, bad type, out of range).

Every error is an :class:`~bayesarb.errors.InputError` whose key path is the parameter's
name; the control loop puts the scenario's file and the path of the parameters block in
front (``sensors.ir.params.rays``).
"""

from __future__ import annotations

import functools
import inspect
import math
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

from bayesarb.errors import InputError, UnknownNameError

T = TypeVar("T")

__all__ = ["build", "in_range"]


def build(cls: Callable[..., T], kind: str, name: str, params: Mapping[str, Any]) -> T:
    """``cls(**params)``; an unknown key gets "did you mean", a bad type or value an InputError."""
    allowed, hints = _parameters(cls)
    for key, value in params.items():
        if key not in allowed:
            raise UnknownNameError(f"parameter of {kind} '{name}'", str(key), allowed, key_path=[str(key)])
        at: list[object] = [str(key)]
        problem = _type_problem(hints.get(key), value, at)
        if problem:
            raise InputError(f"{kind} '{name}': {problem}", key_path=at)
    try:
        return cls(**params)
    except InputError as exc:
        raise InputError(f"{kind} '{name}': {exc.problem}", key_path=exc.key_path or None) from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"{kind} '{name}': {exc}") from None


@functools.lru_cache(maxsize=256)
def _parameters(cls: Callable[..., Any]) -> tuple[list[str], dict[str, Any]]:
    """The keyword parameters ``cls`` takes and their type hints. A class whose
    ``__init__`` hands ``**params`` on to its base's takes the base's parameters too (the
    walk goes up the MRO until an ``__init__`` without ``**``). Worked out once per class
    (a world builds its obstacles' motions every episode); the caller only reads them."""
    names: list[str] = []
    hints: dict[str, Any] = {}
    for init in ([k.__init__ for k in cls.__mro__] if isinstance(cls, type) else [cls]):  # type: ignore[misc]
        if init is object.__init__:
            break
        found = inspect.signature(init).parameters
        names += [p for p, v in found.items()
                  if p != "self" and v.kind not in (v.VAR_POSITIONAL, v.VAR_KEYWORD) and p not in names]
        try:
            hints = {**typing.get_type_hints(init), **hints}
        except Exception:  # noqa: BLE001 - hints that do not resolve just skip the type check
            pass
        if not any(v.kind is v.VAR_KEYWORD for v in found.values()):
            break
    return names, hints


_SEQUENCES = {tuple, list, typing.Sequence, Sequence}


def _type_problem(hint: Any, value: Any, at: list[object] | None = None) -> str:
    """What is wrong with ``value`` for a parameter annotated ``hint`` ("" when nothing).
    A list's items are checked against the hint's item type (``list[int]``,
    ``tuple[int, ...]``, ``Sequence[Sequence[float]]``): the index of the first wrong
    one is appended to ``at``, the key path."""
    if hint is None:
        return ""
    # the members of a union (``float | None``); any other hint (``list[int]``) is its own
    args = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    optional = type(None) in args
    if value is None:
        return "" if optional or hint is type(None) else "must be given a value, got null"
    base = {a for a in args if a is not type(None)}
    origins = {typing.get_origin(a) or a for a in base}
    if float in base:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"must be a number, got {value!r}"
        if not math.isfinite(value):
            return f"must be a finite number, got {value!r}"
    elif int in base:
        if isinstance(value, bool) or not isinstance(value, int):
            return f"must be an integer, got {value!r}"
    elif bool in base:
        if not isinstance(value, bool):
            return f"must be true or false, got {value!r}"
    elif str in base:
        if not isinstance(value, str):
            return f"must be a string, got {value!r}"
    elif origins & _SEQUENCES:
        if not isinstance(value, (list, tuple)):
            return f"must be a list, got {value!r}"
        items = {i for a in base if (typing.get_origin(a) or a) in _SEQUENCES
                 for i in typing.get_args(a) if i is not Ellipsis}
        if len(items) == 1:  # one item type (list[int] | tuple[int, ...]): every item is one
            item = items.pop()
            for k, v in enumerate(value):
                inner: list[object] = []
                problem = _type_problem(item, v, inner)
                if problem:
                    if at is not None:
                        at.extend([k, *inner])
                    return problem
    return ""


def in_range(key: str, value: Any, lo: float | None = None, hi: float | None = None, *,
             lo_open: bool = False, hi_open: bool = False) -> float:
    """``float(value)``, checked to lie in the interval; else an InputError at ``key``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"must be a number, got {value!r}", key_path=[key]) from None
    below = lo is not None and (x <= lo if lo_open else x < lo)
    above = hi is not None and (x >= hi if hi_open else x > hi)
    if not math.isfinite(x) or below or above:
        left = "-inf" if lo is None else f"{lo:g}"
        right = "inf" if hi is None else f"{hi:g}"
        interval = ("(" if lo_open or lo is None else "[") + f"{left}, {right}" + (")" if hi_open or hi is None else "]")
        raise InputError(f"must lie in {interval}, got {value!r}", key_path=[key])
    return x
