"""The documented limits on input size and work (``docs/limits.md`` lists each with its reason).

Every limit is checked before the work it bounds starts, and breaking one is an
:class:`~bayesarb.errors.InputError` (exit code 2) that names the limit, the value that
broke it and, where raising it is legitimate, the environment variable that raises it
(``BAYESARB_MAX_TICKS=500000 bayesarb run ...``). Limits that guard against hostile
documents (alias expansion) have no variable.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

from .errors import InputError

__all__ = ["Limit", "LIMITS", "limit", "check_limit", "check_limit_variables", "env_switch", "path_problem"]


#: the largest value a limit's variable may set (about 2**60: every bound still fits an index)
MAX_LIMIT = 10**18


@dataclass(frozen=True)
class Limit:
    """One limit: its name, default value, unit, the variable that raises it (if any) and why it exists."""

    name: str
    default: int
    unit: str
    reason: str
    env: str | None = None

    @property
    def value(self) -> int:
        """The limit in force: the default, or the environment variable's value when set."""
        if self.env is None:
            return self.default
        raw = os.environ.get(self.env, "").strip()
        if not raw:
            return self.default
        try:
            value = int(raw.replace("_", ""))
        except ValueError:
            value = 0
        if not 1 <= value <= MAX_LIMIT:  # beyond it a bound no longer fits a size or an index
            raise InputError(f"must be a positive integer of at most {MAX_LIMIT:,}, got {raw[:40]!r}",
                             key_path=self.env)
        return value

    def how_to_raise(self) -> str:
        if self.env is None:
            return "this limit guards against hostile input and cannot be raised"
        return f"set {self.env} to raise it"

    def check(self, value: float, *, what: str, file: object | None = None,
              key_path: Sequence[object] | str | None = None) -> None:
        """Raise :class:`InputError` when ``value`` exceeds the limit; ``what`` says what was counted."""
        bound = self.value
        if value > bound:
            shown = f"{value:,.0f}" if value < 1e15 else f"{value:.3g}"
            raise InputError(f"{what} is {shown}, above the limit of {bound:,} {self.unit} "
                             f"({self.name}; {self.how_to_raise()})", file=file, key_path=key_path)


_ALL = (
    Limit("file size", 4 * 1024 * 1024, "bytes",
          "a scenario or network file is a few kilobytes; 4 MiB of YAML takes seconds to parse",
          "BAYESARB_MAX_FILE_BYTES"),
    Limit("YAML nodes", 1_000_000, "nodes after alias expansion",
          "aliases let a small file expand exponentially (the 'billion laughs'); the expanded "
          "document is what every later step walks"),
    Limit("network nodes", 1_000, "nodes",
          "inference cost and the network file grow with the node count; the paper's network has 21",
          "BAYESARB_MAX_NODES"),
    Limit("node states", 1_000, "states per node",
          "a CPT grows with the product of its node's and parents' state counts", "BAYESARB_MAX_STATES"),
    Limit("CPT cells", 1_000_000, "CPT cells per network",
          "every cell is a probability the file spells out and every engine stores",
          "BAYESARB_MAX_CPT_CELLS"),
    Limit("ticks per episode", 100_000, "ticks",
          "an episode runs about 10,000 ticks per second; 100,000 ticks is about 3 hours of "
          "simulated time at the default 0.1 s", "BAYESARB_MAX_TICKS"),
    Limit("physics steps per episode", 2_000_000, "physics steps",
          "pybullet advances every physics step of the episode", "BAYESARB_MAX_PHYSICS_STEPS"),
    Limit("trials per command", 100_000, "trials per arm",
          "every trial is a whole episode and its seed and summary are kept in memory",
          "BAYESARB_MAX_TRIALS"),
    Limit("fixed positions", 1_000, "fixed cylinders (or inner walls)",
          "every cylinder is tested against every ray at every tick", "BAYESARB_MAX_POSITIONS"),
    Limit("rays per sensor", 64, "rays per sensor",
          "every ray is cast at every tick; 2 rays per IR sensor are the default",
          "BAYESARB_MAX_RAYS"),
    Limit("spread ticks", 100_000, "ticks (spread --ticks)",
          "spread prints a table per tick", "BAYESARB_MAX_SPREAD_TICKS"),
    Limit("random evidence rows", 100_000, "rows (engines compare --random-evidence)",
          "every row is answered by every engine and by the reference", "BAYESARB_MAX_EVIDENCE_ROWS"),
    Limit("evidence sequence rows", 100_000, "rows (infer --sequence)",
          "every row is one query answered and printed", "BAYESARB_MAX_SEQUENCE_ROWS"),
    Limit("timed repeats", 1_000_000, "repeats (engines compare --repeats)",
          "each repeat is one timed query per engine", "BAYESARB_MAX_REPEATS"),
    Limit("worker processes", 256, "worker processes (--jobs)",
          "each worker holds its own copy of the controller", "BAYESARB_MAX_JOBS"),
    Limit("sweep points", 100_000, "points per sweep",
          "every point's scenario is built and validated before a trial runs, and kept in memory",
          "BAYESARB_MAX_SWEEP_POINTS"),
    Limit("trials per sweep", 2_000_000, "trials per sweep (points x arms x trials)",
          "every trial's key and seed are listed before the sweep starts, and its record is read back "
          "on --resume", "BAYESARB_MAX_SWEEP_TRIALS"),
)

#: every limit by name
LIMITS: dict[str, Limit] = {lim.name: lim for lim in _ALL}


def limit(name: str) -> Limit:
    """The limit called ``name`` (a key of :data:`LIMITS`)."""
    return LIMITS[name]


def check_limit_variables() -> None:
    """Read every limit's variable that is set: a bad value is bad input at the start of a
    command, not only once (if ever) its limit is checked."""
    for lim in LIMITS.values():
        if lim.env is not None and os.environ.get(lim.env, "").strip():
            lim.value  # noqa: B018 - read for its check


def check_limit(name: str, value: float, *, what: str, file: object | None = None,
                key_path: Sequence[object] | str | None = None) -> None:
    """Shorthand for ``limit(name).check(...)``."""
    LIMITS[name].check(value, what=what, file=file, key_path=key_path)


_SWITCH_WORDS = {"": False, "0": False, "false": False, "no": False, "off": False,
                 "1": True, "true": True, "yes": True, "on": True}


def env_switch(name: str) -> bool:
    """An on/off environment variable: unset, empty, ``0``, ``false``, ``no`` or ``off`` is off;
    ``1``, ``true``, ``yes`` or ``on`` (any case) is on. Anything else is an
    :class:`~bayesarb.errors.InputError` naming the variable: ``false`` must not mean on."""
    raw = os.environ.get(name, "")
    try:
        return _SWITCH_WORDS[raw.strip().lower()]
    except KeyError:
        raise InputError(f"must be 1 or 0 (true/false, yes/no, on/off), got {raw[:40]!r}", key_path=name) from None


def path_problem(path: str | os.PathLike[str]) -> str | None:
    """What is wrong with ``path`` when no file can have it -- a name in it longer than the
    file system allows (255 bytes), or a NUL character -- else ``None``. Checked before a
    path is looked at: ``os.stat`` raises on such a path instead of answering."""
    if "\0" in os.fspath(path):
        return "the path holds a NUL character, which no file name may hold"
    try:
        name_max = os.pathconf("/", "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):  # not POSIX: the common limit
        name_max = 255
    for part in os.fspath(path).replace(os.sep, "/").split("/"):
        size = len(os.fsencode(part))
        if size > name_max:
            return f"the name {part[:40]!r}... is {size:,} bytes long, above the file system's {name_max}"
    return None
