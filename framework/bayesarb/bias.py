"""The paper's own contribution: the bias β a Bayesian network adds to the behavior
network's activation (Min & Cho, equation 4).

An effect node of the network (:class:`~bayesarb.bayesnet.Effect`) maps its states to
competence modules. When every gate state of the effect is strictly the most probable
state of its node (:func:`gate_holds`), the module its own most probable state points at
gets ``weight * ξ``; every other module gets 0 (:func:`compute_bias`).
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .bayesnet import BayesianNetwork, Effect

__all__ = ["compute_bias", "gate_holds"]

def gate_holds(effect: Effect, posteriors: Mapping[str, np.ndarray], model: BayesianNetwork) -> bool:
    """Each gate state must be strictly the most probable state of its node."""
    return _gate(tuple((g, model.node(g).states.index(s)) for g, s in effect.gate), posteriors)


def _gate(gate: tuple[tuple[str, int], ...], posteriors: Mapping[str, np.ndarray]) -> bool:
    """:func:`gate_holds` for the gate's (node, state index) pairs."""
    for gnode, k in gate:
        p = _as_list(posteriors[gnode])
        top = p[k]
        # a NaN anywhere fails the gate, as a comparison with NaN is false
        for i, v in enumerate(p):
            if i != k and not top > v:
                return False
    return True


#: per network, its effects as compute_bias reads them: (node, its states, the gate as
#: (node, state index) pairs, the state -> module map, the weight)
_EFFECTS: weakref.WeakKeyDictionary[Any, list[tuple[str, tuple[str, ...], tuple[tuple[str, int], ...],
                                                     Mapping[str, str | None], float]]] = weakref.WeakKeyDictionary()


def _effects(model: BayesianNetwork) -> list[tuple[str, tuple[str, ...], tuple[tuple[str, int], ...],
                                                  Mapping[str, str | None], float]]:
    table = _EFFECTS.get(model)
    if table is None:
        table = [(e.node, tuple(model.node(e.node).states),
                  tuple((g, model.node(g).states.index(s)) for g, s in e.gate), e.behaviors, e.weight)
                 for e in model.effects]
        _EFFECTS[model] = table
    return table


def _as_list(p: Any) -> list[float]:
    """A posterior vector as Python floats (per-element work on a few states is cheaper
    in plain Python than in numpy)."""
    return p.tolist() if isinstance(p, np.ndarray) else np.asarray(p, dtype=float).tolist()


def _argmax(p: list[float]) -> int:
    """Index of the first largest value, as ``numpy.argmax`` (a NaN counts as largest)."""
    best, k = p[0], 0
    if best != best:
        return 0
    for i in range(1, len(p)):
        v = p[i]
        if v != v:
            return i
        if v > best:
            best, k = v, i
    return k


def compute_bias(
    model: BayesianNetwork,
    posteriors: Mapping[str, np.ndarray],
    xi: float,
    modules: Sequence[str] | None = None,
) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """The paper's β (equation 4) from effect-node posteriors.

    For every effect node whose gate holds, the module mapped to its most probable state
    gets ``weight * ξ``; every other module gets 0. With the paper's weight 1 a module
    gets ξ once, however many effect nodes point at it. In general a module's β is the
    largest positive ``weight * ξ`` aimed at it plus the most negative one, so
    boosts do not add up and one suppression is enough. Ties between states go to the
    first state in the node's order. Returns the bias per module and, per effect node,
    what happened (for explanations).
    """
    bias: dict[str, float] = {m: 0.0 for m in (modules or [])}
    boost: dict[str, float] = {}
    suppress: dict[str, float] = {}
    report: list[dict[str, Any]] = []
    held: dict[tuple[tuple[str, int], ...], bool] = {}  # effects often share one gate
    for node, states, gate_at, behaviors, weight in _effects(model):
        p = _as_list(posteriors[node])
        top = states[_argmax(p)]
        gate = held.get(gate_at)
        if gate is None:
            gate = held[gate_at] = _gate(gate_at, posteriors)
        target = behaviors.get(top) if gate else None
        if target is not None:
            value = weight * float(xi)
            if value >= 0:
                boost[target] = max(boost.get(target, 0.0), value)
            else:
                suppress[target] = min(suppress.get(target, 0.0), value)
        report.append({"node": node, "gate": gate, "most_probable": top, "module": target,
                       "posterior": dict(zip(states, p))})
    for target in boost.keys() | suppress.keys():
        bias[target] = boost.get(target, 0.0) + suppress.get(target, 0.0)
    return bias, report
