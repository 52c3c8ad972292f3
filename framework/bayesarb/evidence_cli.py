"""Command-line evidence: ``--evidence NODE=STATE`` (hard) and ``--soft NODE=p,q,...``
(soft, one likelihood per state in the node's order), shared by ``bayesarb infer`` and
``bayesarb engines compare``.

Every problem is an :class:`~bayesarb.errors.EvidenceError` whose key path names the
option and its value (``--soft d0=0.9,x``), so the command line exits with code 2 and
a one-line message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .bayesnet import BayesianNetwork, Evidence
from .errors import EvidenceError, UnknownNameError
from .fileio import parse_number

__all__ = ["parse_evidence", "parse_hard_item", "parse_soft_item"]


def _split(option: str, item: str, what: str, file: object = None) -> tuple[str, str]:
    node, sep, value = item.partition("=")
    node, value = node.strip(), value.strip()
    if not sep or not node or not value:
        raise EvidenceError(f"expected NODE={what}, got {item!r}", file=file, key_path=f"{option} {item}")
    return node, value


def parse_hard_item(model: BayesianNetwork, item: str, option: str = "--evidence") -> tuple[str, str]:
    """``NODE=STATE`` -> ``(node, state)``, checked against ``model``."""
    node, state = _split(option, item, "STATE", model.source)
    where = f"{option} {item}"
    if node not in model:
        raise UnknownNameError("evidence node", node, model.node_names, file=model.source, key_path=where)
    if state not in model.node(node).states:
        raise UnknownNameError(f"state of node '{node}'", state, model.node(node).states,
                               file=model.source, key_path=where)
    return node, state


def parse_soft_item(model: BayesianNetwork, item: str, option: str = "--soft") -> tuple[str, list[float]]:
    """``NODE=p,q,...`` -> ``(node, likelihoods)``, one non-negative number per state."""
    node, raw = _split(option, item, "p,q,...", model.source)
    where = f"{option} {item}"
    if node not in model:
        raise UnknownNameError("evidence node", node, model.node_names, file=model.source, key_path=where)
    states = model.node(node).states
    values: list[float] = []
    for part in raw.split(","):
        v = parse_number(part)
        if v is None:
            raise EvidenceError(f"{part.strip()!r} is not a number", file=model.source, key_path=where)
        if not math.isfinite(v) or v < 0:
            raise EvidenceError(f"likelihood {part.strip()} must be finite and non-negative", file=model.source,
                                key_path=where)
        values.append(v)
    if len(values) != len(states):
        raise EvidenceError(
            f"node '{node}' has {len(states)} states {list(states)}, got {len(values)} likelihood(s)",
            file=model.source, key_path=where,
        )
    if not any(values):
        raise EvidenceError("likelihoods are all zero: no state is possible", file=model.source, key_path=where)
    return node, values


def parse_evidence(model: BayesianNetwork, hard_items: Sequence[str] = (), soft_items: Sequence[str] = ()) -> Evidence:
    """Build :class:`Evidence` from ``--evidence`` and ``--soft`` items.

    A node named twice (in either option) is an error rather than a silent override.
    """
    hard: dict[str, str] = {}
    soft: dict[str, list[float]] = {}
    for item in hard_items:
        node, state = parse_hard_item(model, item)
        if node in hard or node in soft:
            raise EvidenceError(f"node '{node}' is given evidence twice", file=model.source,
                                key_path=f"--evidence {item}")
        hard[node] = state
    for item in soft_items:
        node, values = parse_soft_item(model, item)
        if node in hard or node in soft:
            raise EvidenceError(f"node '{node}' is given evidence twice", file=model.source,
                                key_path=f"--soft {item}")
        soft[node] = values
    return Evidence(hard=hard, soft=soft)
