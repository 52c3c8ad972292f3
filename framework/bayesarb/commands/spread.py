"""``bayesarb spread``: run a behavior network alone on a fixed set of true propositions.

::

    bayesarb spread NETWORK --state P,Q,... [--ticks N] [--bias MODULE=x]... [--dynamics NAME] [--json]

``--bias MODULE=x`` gives the final β of a module (x ≥ 0, not multiplied by ξ); modules
without one get 0. A proposition in ``--state`` that the network does not name is an
error (exit 2) when it looks like a typo of one it names (similarity ≥ 0.8: "did you
mean"), otherwise a warning on stderr: it cannot change anything and is ignored.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import sys
import warnings
from collections.abc import Iterable

from ..behaviornet import PARAMETER_SCALE, BehaviorNetworkSpec, BehaviorNetworkWarning, load_behavior_network
from ..errors import InputError, UnknownNameError
from ..fileio import parse_name_list, parse_number
from ..interfaces import TickRecord
from ..plugins import get_host

__all__ = ["run", "parse_state", "parse_bias", "spread", "load_quietly"]

#: similarity (difflib ratio) above which an unknown proposition counts as a typo
TYPO_CUTOFF = 0.8

_TABLE_COMPONENTS = ("state", "goals", "protected", "backward", "forward", "conflictor", "decay_factor", "bias")


def parse_state(text: str, spec: BehaviorNetworkSpec) -> tuple[frozenset[str], list[str]]:
    """``"P,Q"`` → the set of propositions, and the warnings for unused ones. An empty
    text is the empty state; an empty item (``P,,Q``, ``,``) or a proposition named twice
    is refused: it is a slip in the list, not a state."""
    names = parse_name_list(text, "--state", "proposition", "nothing,near_light")
    notes: list[str] = []
    known = sorted(spec.propositions)
    for p in names:
        if p in spec.propositions:
            continue
        # only a near-certain typo is an error: a perception's real propositions that the
        # network does not use (obstacle_left next to near_obstacle) must stay a warning
        if difflib.get_close_matches(p, known, n=1, cutoff=TYPO_CUTOFF):
            raise UnknownNameError("proposition", p, known, key_path="--state")
        notes.append(f"proposition '{p}' is not used by any module of '{spec.name}'; ignored")
    return frozenset(names), notes


def parse_bias(items: Iterable[str], spec: BehaviorNetworkSpec) -> dict[str, float]:
    """``["MODULE=x", ...]`` → β per module name (validated)."""
    bias: dict[str, float] = {}
    names = spec.module_names
    for item in items:
        module, sep, value = item.partition("=")
        module = module.strip()
        if not sep or not module:
            raise InputError(f"expected MODULE=x, got {item!r}", key_path="--bias")
        if module not in names:
            raise UnknownNameError("module", module, names, key_path="--bias")
        x = parse_number(value)
        if x is None:
            raise InputError(f"bias of '{module}' must be a number, got {value.strip()!r}", key_path="--bias")
        if not math.isfinite(x) or x < 0:
            raise InputError(f"bias of '{module}' must be finite and >= 0, got {value.strip()!r}", key_path="--bias")
        if x > PARAMETER_SCALE:
            raise InputError(f"bias of '{module}' must be at most {PARAMETER_SCALE:g}, got {value.strip()!r}",
                             key_path="--bias")
        if module in bias:
            raise InputError(f"module '{module}' is given twice", key_path="--bias")
        bias[module] = x
    return bias


def spread(
    spec: BehaviorNetworkSpec, state: Iterable[str], ticks: int, bias: dict[str, float] | None = None,
    dynamics: str = "maes",
) -> list[TickRecord]:
    """Run ``ticks`` ticks of ``dynamics`` on a fixed state and bias; return the records."""
    net = get_host().get("dynamics", dynamics, key_path="--dynamics").factory(spec)
    net.reset()
    state = frozenset(state)
    return [net.step(state, bias) for _ in range(ticks)]


def _table(rec: TickRecord, names: list[str]) -> str:
    head = f"tick {rec.tick}   θ = {rec.theta:.4g}   selected: {rec.selected or '-'}"
    cols = ("module", "exec", "activation") + _TABLE_COMPONENTS
    rows = []
    for m in names:
        comp = rec.components[m]
        mark = "*" if m == rec.selected else ""
        rows.append([m + mark, "yes" if rec.executable[m] else "no", f"{rec.activation[m]:.4f}"]
                    + [f"{comp.get(k, float('nan')):.4f}" for k in _TABLE_COMPONENTS])
    widths = [max(len(c), *(len(r[k]) for r in rows)) for k, c in enumerate(cols)]
    lines = [head, "  ".join(c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(cols, widths)))]
    for r in rows:
        lines.append("  ".join(v.ljust(w) if k == 0 else v.rjust(w) for k, (v, w) in enumerate(zip(r, widths))))
    return "\n".join(lines)


def load_quietly(path: str, command: str) -> BehaviorNetworkSpec:
    """Load a network, printing its warnings as one line each instead of Python's format."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BehaviorNetworkWarning)
        spec = load_behavior_network(path)
    for w in spec.warnings:
        print(f"bayesarb {command}: warning: {spec.source}: {w}", file=sys.stderr)
    return spec


def run(args: argparse.Namespace) -> int:
    spec = load_quietly(args.network, "spread")
    state, notes = parse_state(args.state, spec)
    bias = parse_bias(args.bias, spec)
    for note in notes:
        print(f"bayesarb spread: warning: {note}", file=sys.stderr)
    records = spread(spec, state, args.ticks, bias, args.dynamics)
    if args.json:
        print(json.dumps({"ticks": [
            {"activation": dict(r.activation), "selected": r.selected, "theta": r.theta} for r in records
        ]}, indent=2))
        return 0
    print(f"{spec.name}: dynamics {args.dynamics}, state {{{', '.join(sorted(state))}}}"
          + (f", bias {bias}" if bias else ""))
    for rec in records:
        print()
        print(_table(rec, spec.module_names))
    print("\n* = selected; activation = D + β, the value the selection compares with θ")
    return 0
