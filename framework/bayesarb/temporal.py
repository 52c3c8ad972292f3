"""Temporal (two-slice) Bayesian networks and the filter that runs them tick by tick.

A network file may say which of its nodes are *carried* from one tick to the next; a
node of tick t may then have parents from tick t−1, written ``NODE@prev``::

    temporal:
      carried: [motion]                  # nodes whose previous-tick value others may use
      initial: {motion: [0.5, 0.3, 0.2]} # the previous slice at the first tick (default uniform)
    nodes:
      - name: motion
        states: [static, crossing, approaching]
        parents: [motion@prev]           # its CPT is the transition P(motion_t | motion_t-1)
        cpt: [[0.9, 0.05, 0.05], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]]

How it is computed (one static query per tick). The loaded model is one slice plus two
virtual nodes:

* ``@prev``, a root whose states are the joint states of the carried nodes (uniform
  CPT). Every ``X@prev`` parent becomes this one parent (its CPT rows are copied to the
  joint states that agree on ``X``). The filter gives ``@prev`` soft evidence equal to
  the previous tick's posterior *joint* over the carried nodes — the initial product
  distribution at the first tick — which, with a uniform CPT, is the same as a prior;
  the CPTs of the nodes with ``@prev`` parents push it through the transition.
* ``@next``, a deterministic child of the carried nodes of this tick (one state per
  joint state). Its posterior marginal *is* the joint posterior over the carried nodes,
  and, as its parents are married, they share a clique of the junction tree: the same
  query that gives this tick's marginals gives next tick's prior.

Carried nodes that no path of the slice joins (the two-slice graph taken undirected,
``X@prev`` as ``X``) stay independent whatever the evidence, and their initial
distributions are independent: their joint is the product of the groups' joints at
every tick, exactly. Each such *group* gets its own pair of virtual nodes (``@prev`` and
``@next`` for the first, ``@prev2`` and ``@next2`` for the second, ...), so a tick hands
on the groups' joints (say 5 + 8 states) instead of their product (40), and the slice's
cliques stay that small.

An engine that filters sets ``temporal = True`` and inherits :class:`TemporalFilter`
(``reset()`` at episode start; ``posteriors(evidence)`` is then one tick). The
independent truth is :func:`unroll`: the same network written out over T ticks as one
static network, queried by brute-force enumeration (``bayesarb.testing.engine``).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np

from .errors import EvidenceError, InputError, ModelError

__all__ = ["Temporal", "TemporalFilter", "PREV", "NEXT", "PREV_SUFFIX", "parse_temporal", "carried_groups", "build_slice",
           "unroll", "is_prev", "require_static"]

#: The virtual nodes of a temporal model.
PREV, NEXT = "@prev", "@next"
#: ``NODE@prev`` names the previous tick's value of a carried node.
PREV_SUFFIX = "@prev"


def require_static(model: Any, why: str) -> None:
    """Refuse a temporal ``model`` where a command needs a static one, naming its file;
    ``why`` says what the command does that a network whose ticks depend on each other
    cannot take (``learn``, ``engines compare``)."""
    t = model.temporal
    if t is not None:
        raise InputError(f"network '{model.name}' is temporal (temporal.carried: {', '.join(t.carried)}): {why}",
                         file=model.source)


def is_prev(name: str) -> bool:
    return name.endswith(PREV_SUFFIX) and len(name) > len(PREV_SUFFIX)


@dataclass(frozen=True)
class Temporal:
    """What makes a model temporal: its carried nodes, their initial distributions and
    the slice as written (``slice_nodes``: nodes with ``NODE@prev`` parents)."""

    carried: tuple[str, ...]
    cards: tuple[int, ...]
    initial: Mapping[str, np.ndarray]
    slice_nodes: tuple[Any, ...]
    #: the independent groups of carried nodes (indices into ``carried``, in its order)
    groups: tuple[tuple[int, ...], ...]
    #: per group, its virtual nodes ``(@prev…, @next…)``
    virtual: tuple[tuple[str, str], ...]

    @functools.cached_property
    def virtual_names(self) -> frozenset[str]:
        """Every virtual node's name (no evidence may name them; outputs leave them out)."""
        return frozenset(v for pair in self.virtual for v in pair)

    def initial_joint(self) -> list[np.ndarray]:
        """The first tick's prior over the previous slice: per group, its joint
        flattened in C order (the product of its nodes' initial distributions)."""
        out = []
        for group in self.groups:
            joint = np.ones(())
            for i in group:
                joint = np.multiply.outer(joint, self.initial[self.carried[i]])
            out.append(joint.reshape(-1))
        return out

    def joint_table(self, flats: Sequence[np.ndarray]) -> np.ndarray:
        """The groups' flat joints (their ``@next`` posteriors) as the joint over every
        carried node, one axis per node in ``carried`` order (their outer product)."""
        joint = np.ones(())
        order: list[int] = []
        for group, flat in zip(self.groups, flats):
            joint = np.multiply.outer(joint, np.asarray(flat).reshape([self.cards[i] for i in group]))
            order.extend(group)
        return joint.transpose(np.argsort(order))


def parse_temporal(raw: Any, states_of: Mapping[str, Sequence[str]], file: str | None) -> tuple[tuple[str, ...], dict[str, np.ndarray]]:
    """Check the ``temporal:`` section against the nodes; return carried names and
    initial distributions."""
    def err(msg: str, *key: object) -> ModelError:
        return ModelError(msg, file=file, key_path=["temporal", *key])

    if not isinstance(raw, Mapping):
        raise err("must be a mapping with 'carried' (and optionally 'initial')")
    extra = set(raw) - {"carried", "initial", "description"}
    if extra:
        raise err(f"unknown key(s) {sorted(map(str, extra))}")
    carried = raw.get("carried")
    if not isinstance(carried, list) or not carried:
        raise err("must be a non-empty list of node names", "carried")
    from .errors import UnknownNameError
    names: list[str] = []
    for j, c in enumerate(carried):
        if not isinstance(c, str) or c not in states_of:
            raise UnknownNameError("carried node", str(c), states_of, file=file, key_path=["temporal", "carried", j])
        if c in names:
            raise err(f"node '{c}' is listed twice", "carried", j)
        names.append(c)
    from .limits import limit
    limit("node states").check(math.prod(len(states_of[c]) for c in names),
                               what="the joint states of the carried nodes", file=file,
                               key_path="temporal.carried")
    initial_raw = raw.get("initial", {}) or {}
    if not isinstance(initial_raw, Mapping):
        raise err("must map carried nodes to distributions over their states", "initial")
    initial: dict[str, np.ndarray] = {}
    for c in names:
        k = len(states_of[c])
        initial[c] = np.full(k, 1.0 / k)
    for c, vec in initial_raw.items():
        if c not in names:
            raise UnknownNameError("carried node", str(c), names, file=file, key_path=["temporal", "initial"])
        from .bayesnet import ALL_NUMBERS, first_non_number  # loaded: the network loader calls this

        try:
            if first_non_number(vec) is not ALL_NUMBERS:  # '0.5' or true would be converted
                raise ValueError
            arr = np.array(vec, dtype=float)
        except (TypeError, ValueError):
            raise err(f"must be a list of {len(states_of[c])} probabilities, got {vec!r}", "initial", c) from None
        if arr.shape != (len(states_of[c]),):
            raise err(f"has {arr.size} values, node '{c}' has {len(states_of[c])} states "
                      f"{list(states_of[c])}", "initial", c)
        if not np.all(np.isfinite(arr)) or np.any(arr < 0) or not math.isclose(float(arr.sum()), 1.0, abs_tol=1e-6):
            raise err(f"must be probabilities summing to 1, got {arr.tolist()}", "initial", c)
        initial[c] = arr
    return tuple(names), initial


def carried_groups(nodes: Sequence[Any], carried: Sequence[str]) -> tuple[tuple[int, ...], ...]:
    """The carried nodes split into groups no path of the slice joins (the two-slice
    graph undirected, ``X@prev`` taken as ``X``); each group's indices into ``carried``
    in order, the groups in the order of their first node."""
    graph: nx.Graph[str] = nx.Graph()
    graph.add_nodes_from(n.name for n in nodes)
    graph.add_edges_from((n.name, p[: -len(PREV_SUFFIX)] if is_prev(p) else p) for n in nodes for p in n.parents)
    component = {name: k for k, names in enumerate(nx.connected_components(graph)) for name in names}
    groups: dict[int, list[int]] = {}
    for i, c in enumerate(carried):
        groups.setdefault(component[c], []).append(i)
    return tuple(tuple(g) for g in groups.values())


def build_slice(nodes: Sequence[Any], carried: Sequence[str], initial: Mapping[str, np.ndarray],
                node_cls: Any) -> tuple[list[Any], Temporal]:
    """The static model of one slice: ``X@prev`` parents folded into their group's
    ``@prev`` node, plus the group's ``@next`` (see the module docstring)."""
    by_name = {n.name: n for n in nodes}
    cards = tuple(by_name[c].cardinality for c in carried)
    groups = carried_groups(nodes, carried)
    virtual = tuple((PREV, NEXT) if g == 0 else (f"{PREV}{g + 1}", f"{NEXT}{g + 1}") for g in range(len(groups)))
    group_of = {carried[i]: g for g, members in enumerate(groups) for i in members}
    # per group: its joint states' names and the component index of each joint state,
    # per carried node of the group
    joint_states, comp = [], {}
    for members in groups:
        names = [carried[i] for i in members]
        combos = list(itertools.product(*(range(by_name[c].cardinality) for c in names)))
        joint = tuple("|".join(by_name[c].states[k] for c, k in zip(names, combo)) for combo in combos)
        if len(set(joint)) < len(joint):  # states holding '|' ran two pairs into one name
            joint = tuple("|".join(map(str, combo)) for combo in combos)
        joint_states.append(joint)
        comp.update({c: np.array(idx, dtype=np.intp) for c, idx in zip(names, zip(*combos))})
    out: list[Any] = []
    for n in nodes:
        prev_axes = [i for i, p in enumerate(n.parents) if is_prev(p)]
        if not prev_axes:
            out.append(n)
            continue
        g = group_of[n.parents[prev_axes[0]][: -len(PREV_SUFFIX)]]  # one path joins them all: one group
        prev = virtual[g][0]
        size = len(joint_states[g])
        keep = [i for i, p in enumerate(n.parents) if not is_prev(p)]
        # new parent order: the group's @prev where the first NODE@prev was, the others in place
        order: list[Any] = []
        for i, p in enumerate(n.parents):
            if i in keep:
                order.append(i)
            elif i == prev_axes[0]:
                order.append(PREV)
        table = np.empty([size if o == PREV else n.cpt.shape[o] for o in order] + [n.cardinality])
        for j in range(size):
            index: list[Any] = []
            for i, p in enumerate(n.parents):
                index.append(int(comp[p[: -len(PREV_SUFFIX)]][j]) if i in prev_axes else slice(None))
            rows = n.cpt[tuple(index)]  # axes: kept parents in order, then own states
            at = order.index(PREV)
            dest: list[slice | int] = [slice(None)] * table.ndim
            dest[at] = j
            table[tuple(dest)] = rows
        table.setflags(write=False)
        parents = tuple(prev if o == PREV else n.parents[o] for o in order)
        out.append(node_cls(n.name, n.states, parents, table))
    for g in reversed(range(len(groups))):
        size = len(joint_states[g])
        uniform = np.full(size, 1.0 / size)
        uniform.setflags(write=False)
        out.insert(0, node_cls(virtual[g][0], joint_states[g], (), uniform))
    for g, members in enumerate(groups):
        ident = np.eye(len(joint_states[g])).reshape(*(cards[i] for i in members), len(joint_states[g]))
        ident.setflags(write=False)
        out.append(node_cls(virtual[g][1], joint_states[g], tuple(carried[i] for i in members), ident))
    return out, Temporal(tuple(carried), cards, dict(initial), tuple(nodes), groups, virtual)


def unroll(model: Any, ticks: int) -> Any:
    """The temporal ``model`` written out over ``ticks`` ticks as one static network:
    node ``X`` of tick t is ``X#t``; the previous slice of the first tick is the carried
    nodes ``X#-1``, independent roots with the initial distributions. Built from the
    slice as written (not from the virtual nodes), for brute-force checks."""
    from .bayesnet import BayesianNetwork, Node

    t = model.temporal
    if t is None:
        raise InputError(f"network '{model.name}' is not temporal")
    nodes = [Node(f"{c}#-1", model.node(c).states, (), np.asarray(t.initial[c])) for c in t.carried]
    for k in range(ticks):
        for n in t.slice_nodes:
            parents = tuple(f"{p[: -len(PREV_SUFFIX)]}#{k - 1}" if is_prev(p) else f"{p}#{k}" for p in n.parents)
            nodes.append(Node(f"{n.name}#{k}", n.states, parents, n.cpt))
    return BayesianNetwork(nodes, name=f"{model.name} unrolled over {ticks} ticks")


class TemporalFilter:
    """Filtering for an engine whose static query is ``_static_posteriors``: each tick's
    prior over the carried nodes is the previous tick's posterior joint, pushed through
    the transition CPTs. ``reset()`` starts an episode."""

    model: Any
    _joint: list[np.ndarray] | None = None  # per group of carried nodes, its flat joint

    def reset(self) -> None:
        """Forget the past: the next tick starts from the initial distributions."""
        t = self.model.temporal
        self._joint = None if t is None else t.initial_joint()

    @property
    def carried_joint(self) -> np.ndarray | None:
        """The posterior joint over the carried nodes after the last tick (one axis per
        carried node), the prior of the next; ``None`` for a static model."""
        t = self.model.temporal
        if t is None or self._joint is None:
            return None
        return t.joint_table(self._joint)

    def _static_posteriors(self, evidence: Any) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def filter_tick(self, evidence: Any) -> dict[str, np.ndarray]:
        """One tick of a temporal model: the slice's marginals given this tick's evidence
        and everything since ``reset()``."""
        from .bayesnet import Evidence

        t = self.model.temporal
        hard = {} if evidence is None else dict(evidence.hard)
        soft = {} if evidence is None else dict(evidence.soft)
        virtual = t.virtual_names
        for name in list(hard) + list(soft):
            if name in virtual:
                raise EvidenceError(f"'{name}' is a virtual node of the temporal network; "
                                    "give evidence on the slice's own nodes")
        if self._joint is None:
            self.reset()
        assert self._joint is not None
        for (prev, _), joint in zip(t.virtual, self._joint):
            soft[prev] = joint
        post = self._static_posteriors(Evidence(hard=hard, soft=soft))
        self._joint = [np.asarray(post[nxt], dtype=float).copy() for _, nxt in t.virtual]
        return {k: v for k, v in post.items() if k not in virtual}

    def filter_sequence(self, rows: Sequence[Any]) -> list[dict[str, np.ndarray]]:
        """``reset()``, then one tick per evidence row; the marginals of every tick."""
        self.reset()
        return [self.filter_tick(ev) for ev in rows]
