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

__all__ = ["bias_nodes", "compute_bias", "gate_holds"]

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


#: per network, its effects as compute_bias reads them, (node, its states, the index of
#: its gate, the state -> module map, the weight), and the distinct gates as (node,
#: state index) pairs (effects often share one gate: it is evaluated once per call)
_Table = tuple[list[tuple[str, tuple[str, ...], int, Mapping[str, "str | None"], float]],
               list[tuple[tuple[str, int], ...]]]
_EFFECTS: weakref.WeakKeyDictionary[Any, _Table] = weakref.WeakKeyDictionary()


def _effects(model: BayesianNetwork) -> _Table:
    table = _EFFECTS.get(model)
    if table is None:
        gates: list[tuple[tuple[str, int], ...]] = []
        effects = []
        for e in model.effects:
            gate = tuple((g, model.node(g).states.index(s)) for g, s in e.gate)
            if gate not in gates:
                gates.append(gate)
            effects.append((e.node, tuple(model.node(e.node).states), gates.index(gate), e.behaviors, e.weight))
        table = _EFFECTS[model] = (effects, gates)
    return table


def bias_nodes(model: BayesianNetwork) -> tuple[str, ...]:
    """The nodes whose posteriors :func:`compute_bias` reads: every effect node and
    every gate node, each once, in the model's node order."""
    read = {e.node for e in model.effects} | {g for e in model.effects for g, _ in e.gate}
    return tuple(name for name in model.node_names if name in read)


def _as_list(p: Any) -> list[float]:
    """A posterior vector as Python floats (per-element work on a few states is cheaper
    in plain Python than in numpy)."""
    if p.__class__ is np.ndarray:  # the engines' posteriors: the per-tick case, first
        return p.tolist()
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
    report: bool = True,
) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """The paper's β (equation 4) from effect-node posteriors.

    For every effect node whose gate holds, the module mapped to its most probable state
    gets ``weight * ξ``; every other module gets 0. With the paper's weight 1 a module
    gets ξ once, however many effect nodes point at it. In general a module's β is the
    largest positive ``weight * ξ`` aimed at it plus the most negative one, so
    boosts do not add up and one suppression is enough. Ties between states go to the
    first state in the node's order. Returns the bias per module and, per effect node,
    what happened (for explanations; an empty list with ``report=False``).
    """
    bias: dict[str, float] = dict.fromkeys(modules, 0.0) if modules else {}
    boost: dict[str, float] = {}
    suppress: dict[str, float] = {}
    told: list[dict[str, Any]] = []
    effects, gates = _effects(model)
    held: list[bool | None] = [None] * len(gates)
    for node, states, g, behaviors, weight in effects:
        p = _as_list(posteriors[node])
        top = states[_argmax(p)]
        gate = held[g]
        if gate is None:
            gate = held[g] = _gate(gates[g], posteriors)
        target = behaviors.get(top) if gate else None
        if target is not None:
            value = weight * float(xi)
            if value >= 0:
                boost[target] = max(boost.get(target, 0.0), value)
            else:
                suppress[target] = min(suppress.get(target, 0.0), value)
        if report:
            told.append({"node": node, "gate": gate, "most_probable": top, "module": target,
                         "posterior": dict(zip(states, p))})
    if boost or suppress:
        for target in boost.keys() | suppress.keys():
            bias[target] = boost.get(target, 0.0) + suppress.get(target, 0.0)
    return bias, told
