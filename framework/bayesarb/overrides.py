"""``--set KEY.PATH=VALUE``: change any key of a scenario from the command line.

The key path uses the notation of error messages: mapping keys joined by dots, list
items by index (``moving_obstacles[0].speed`` or ``moving_obstacles.0.speed``). VALUE is
read as YAML by the loader every input file goes through
(:func:`bayesarb.fileio.parse_yaml`: YAML 1.2 scalars, aliases bounded), so ``0.1`` and
``1e-3`` are numbers, ``[1, 2]`` a list, ``null`` null and ``exact`` or ``yes`` a string. Overrides apply to the file's document
before it is checked, in the order given, so the result is checked exactly like a file
that says the same thing; paths set this way resolve relative to the scenario file.
"""

from __future__ import annotations

import copy
import re
from collections.abc import MutableMapping, Sequence
from typing import Any

from .errors import InputError

__all__ = ["Override", "parse_override", "parse_value", "apply_overrides"]

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


class Override:
    """One ``KEY.PATH=VALUE`` item: ``path`` (keys and list indices) and ``value``."""

    def __init__(self, text: str, path: list[str | int], value: Any) -> None:
        self.text = text
        self.path = path
        self.value = value

    @property
    def key(self) -> str:
        return self.text.split("=", 1)[0].strip()


def parse_override(text: str) -> Override:
    """Parse ``KEY.PATH=VALUE``; a malformed item is an :class:`InputError` naming it."""
    if "=" not in text:
        raise InputError(f"--set {text!r}: expected KEY.PATH=VALUE")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise InputError(f"--set {text!r}: the key path is empty")
    path: list[str | int] = []
    pos = 0
    for m in _PART.finditer(key):
        between = key[pos:m.start()]
        name, index = m.group(1), m.group(2)
        # the first part stands alone, a name follows a '.', an index follows directly
        # (``moving_obstacles[0]x`` is no path: it was read as moving_obstacles[0].x)
        if between != ("" if not path or index is not None else "."):
            raise InputError(f"--set {text!r}: cannot read the key path at {key[pos:]!r}")
        digits = index if index is not None else name if name.isdigit() else None
        if digits is not None and len(digits) > 18:  # no list is that long; int() refuses 4,300 digits
            raise InputError(f"--set {key[:80]!r}: the index {digits[:20]}... ({len(digits):,} digits) is too large")
        path.append(int(digits) if digits is not None else name)
        pos = m.end()
    if key[pos:] or not path:
        raise InputError(f"--set {text!r}: cannot read the key path {key!r}")
    return Override(text, path, parse_value(raw, f"--set {text!r}"))


def parse_value(raw: str, item: str) -> Any:
    """A command-line VALUE read as YAML by the input files' loader (an empty one is
    ``""``); a bad one is an :class:`InputError` naming ``item``."""
    from .fileio import parse_yaml

    if not raw.strip():
        return ""
    try:
        return parse_yaml(raw)
    except InputError as exc:
        problem = exc.problem.removeprefix("invalid YAML: ")
        raise InputError(f"{item}: the value is not valid YAML ({problem})") from None


def apply_overrides(doc: Any, overrides: Sequence[str], file: object | None = None) -> Any:
    """A copy of ``doc`` with every ``KEY.PATH=VALUE`` of ``overrides`` applied.

    Missing mapping keys along the path are created; a list index must exist; a path
    through a value that is neither a mapping nor a list is an :class:`InputError`.
    """
    if not overrides:
        return doc
    out = copy.deepcopy(doc) if doc is not None else {}
    if not isinstance(out, dict):
        raise InputError("--set needs a scenario that is a mapping", file=file)
    for text in overrides:
        item = parse_override(text)
        node: Any = out
        for depth, part in enumerate(item.path):
            last = depth == len(item.path) - 1
            where = item.path[:depth + 1]
            if isinstance(node, list):
                if not isinstance(part, int):
                    raise InputError(f"--set {item.key}: {_fmt(item.path[:depth])} is a list; "
                                     f"use an index like [0]", file=file, key_path=item.path[:depth])
                if not 0 <= part < len(node):
                    raise InputError(f"--set {item.key}: index {part} is out of range (the list has "
                                     f"{len(node)} item(s))", file=file, key_path=where)
            elif isinstance(node, MutableMapping):  # (the loader's dicts)
                part = str(part)
                if not last and part not in node:
                    node[part] = {}
            else:
                raise InputError(f"--set {item.key}: {_fmt(item.path[:depth])} is a "
                                 f"{type(node).__name__}, not a mapping or a list", file=file,
                                 key_path=item.path[:depth])
            if last:
                node[part] = item.value
            else:
                node = node[part]
    return out


def _fmt(path: Sequence[str | int]) -> str:
    from .errors import format_key_path

    return format_key_path(path) or "the scenario"
