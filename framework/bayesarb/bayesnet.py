"""Discrete Bayesian networks: the model, its YAML loader and validation, and evidence.
The paper's bias β from effect-node posteriors (its equation 4) is :mod:`bayesarb.bias`.

File format (see ``docs/formats.md``)::

    name: example
    nodes:
      - name: d0
        states: [near, far]
        cpt: [0.5, 0.5]
      - name: left_object
        states: [front2left, left, rear2left, none]
        parents: [d0, d1]
        cpt: [[[...], [...]], [[...], [...]]]   # one level per parent, innermost = own states
    effects:                                     # optional: the β mapping
      - node: left_turn
        gate: {distance_of_obstacles: approach}  # each must be its node's most probable state
        behaviors: {turn_left: turn_left, no_turn: null}   # state -> module (null = none)
        weight: 1                                # optional: β = weight * ξ; negative suppresses

A file may start from another with ``extends: PATH_OR_PACKAGE:NAME`` and add or replace
nodes and effects (:mod:`bayesarb.extends`). Paths may be package resources
(``bayesarb:paper_bayes``, :mod:`bayesarb.resources`).
"""

from __future__ import annotations

import collections
import itertools
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from .behaviornet import PARAMETER_SCALE
from .errors import EvidenceError, ModelError, UnknownNameError, name_problem, quote_hint
from .extends import BAYESNET_EXTEND_KEYS, EXTENDS_KEY, extend_bayesnet_doc, recording_bases
from .fileio import load_yaml
from .kinds import KIND_BAYESNET, refuse_other_kind
from .limits import limit
from .resources import resolve_model_path
from .temporal import PREV_SUFFIX, Temporal, build_slice, is_prev, parse_temporal

__all__ = [
    "Node",
    "Effect",
    "BayesianNetwork",
    "Evidence",
    "EvidenceBatch",
    "load_bayesnet",
    "shared_bayesnet",
    "bayesnet_from_dict",
    "compute_bias",
    "ROW_TOLERANCE",
]

ROW_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Node:
    """A discrete variable: its states, its parents and its CPT.

    ``cpt`` has shape ``(*[len(states of p) for p in parents], len(states))``.
    """

    name: str
    states: tuple[str, ...]
    parents: tuple[str, ...]
    cpt: np.ndarray

    @property
    def cardinality(self) -> int:
        return len(self.states)


@dataclass(frozen=True)
class Effect:
    """An effect node's mapping from its states to behavior-network modules.

    ``weight`` scales the bias: the module mapped to the most probable state gets
    ``weight * ξ`` while the gate holds. The paper's effects have weight 1; a negative
    weight suppresses the module (see :func:`compute_bias`).
    """

    node: str
    gate: tuple[tuple[str, str], ...]
    behaviors: Mapping[str, str | None]
    weight: float = 1.0


@dataclass(frozen=True)
class Evidence:
    """Hard evidence (``node -> state name``) and soft evidence (``node -> likelihoods``).

    A soft-evidence vector is a likelihood ``P(observation | state)`` per state; it need
    not sum to 1, but must be non-negative and not all zero.
    """

    hard: Mapping[str, str] = field(default_factory=dict)
    soft: Mapping[str, Sequence[float]] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return bool(self.hard) or bool(self.soft)


@dataclass
class EvidenceBatch:
    """Many evidence rows with the same pattern, for vectorized queries.

    ``hard[node]`` is an int array ``(n,)`` of state indices; ``soft[node]`` a float
    array ``(n, n_states)``.
    """

    hard: dict[str, np.ndarray]
    soft: dict[str, np.ndarray]
    size: int

    def __post_init__(self) -> None:
        for name, arr in self.hard.items():
            if np.shape(arr) != (self.size,):
                raise EvidenceError(f"hard evidence on '{name}' has shape {np.shape(arr)}, expected ({self.size},)")
        for name, arr in self.soft.items():
            if np.ndim(arr) != 2 or np.shape(arr)[0] != self.size:
                raise EvidenceError(f"soft evidence on '{name}' has shape {np.shape(arr)}, expected ({self.size}, k)")

    def rows(self, model: "BayesianNetwork | None" = None) -> Iterator[Evidence]:
        """Yield each row as an :class:`Evidence` (hard states given by index)."""
        for i in range(self.size):
            hard: dict[str, Any] = {n: int(a[i]) for n, a in self.hard.items()}
            if model is not None:
                hard = {n: model.node(n).states[s] for n, s in hard.items()}
            yield Evidence(hard=hard, soft={n: a[i] for n, a in self.soft.items()})


class BayesianNetwork:
    """A validated discrete Bayesian network."""

    def __init__(
        self,
        nodes: Sequence[Node],
        name: str = "network",
        effects: Sequence[Effect] = (),
        source: str | None = None,
        temporal: "Temporal | None" = None,
    ) -> None:
        self.name = name
        #: a temporal (two-slice) network's carried nodes and slice as written
        #: (:mod:`bayesarb.temporal`); ``None`` for a static network
        self.temporal = temporal
        self.source = source
        self.nodes: tuple[Node, ...] = tuple(nodes)
        self._by_name = {n.name: n for n in self.nodes}
        self.index = {n.name: i for i, n in enumerate(self.nodes)}
        self.effects: tuple[Effect, ...] = tuple(effects)
        self.graph: nx.DiGraph[str] = nx.DiGraph()
        self.graph.add_nodes_from(self._by_name)
        for n in self.nodes:
            self.graph.add_edges_from((p, n.name) for p in n.parents)
        self.topological_order = tuple(nx.topological_sort(self.graph))

    @property
    def node_names(self) -> list[str]:
        return [n.name for n in self.nodes]

    def node(self, name: str) -> Node:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("node", name, self._by_name, file=self.source) from None

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __len__(self) -> int:
        return len(self.nodes)

    # -- evidence ------------------------------------------------------------------
    def state_index(self, node: str, state: str | int, key_path: str = "") -> int:
        n = self.node(node)
        if isinstance(state, (int, np.integer)) and not isinstance(state, bool):
            if 0 <= int(state) < n.cardinality:
                return int(state)
            raise EvidenceError(
                f"state index {state} out of range for node '{node}' ({n.cardinality} states)",
                key_path=key_path or node,
            )
        if state in n.states:
            return n.states.index(state)
        raise UnknownNameError(f"state of node '{node}'", str(state), n.states, key_path=key_path or node)

    def encode_evidence(self, evidence: Evidence | None) -> tuple[dict[str, int], dict[str, np.ndarray]]:
        """Check evidence against the model; return state indices and likelihood arrays."""
        if evidence is None:
            return {}, {}
        hard: dict[str, int] = {}
        for node, state in evidence.hard.items():
            if node not in self._by_name:
                raise UnknownNameError("evidence node", node, self._by_name)
            hard[node] = self.state_index(node, state)
        soft: dict[str, np.ndarray] = {}
        for node, vec in evidence.soft.items():
            if node not in self._by_name:
                raise UnknownNameError("evidence node", node, self._by_name)
            soft[node] = self.check_likelihood(node, vec)
        return hard, soft

    def check_likelihood(self, node: str, vec: Any, *, batch: bool = False) -> np.ndarray:
        """``vec`` as likelihoods of ``node``'s states: one per state, finite, non-negative and
        not all zero. One query's evidence is one vector; ``batch`` admits one per row."""
        n = self.node(node)
        try:
            if first_non_number(vec) is not ALL_NUMBERS:
                raise ValueError
            arr = np.asarray(vec, dtype=float)
        except (TypeError, ValueError):
            raise EvidenceError(f"soft evidence on '{node}' is not a list of numbers: {vec!r}") from None
        if not batch and arr.ndim > 1:
            raise EvidenceError(f"soft evidence on '{node}' must be one list of {n.cardinality} numbers, "
                                f"got nested lists of shape {list(arr.shape)}")
        if arr.shape[-1:] != (n.cardinality,):
            raise EvidenceError(
                f"soft evidence on '{node}' has {arr.shape[-1] if arr.ndim else 0} values, "
                f"the node has {n.cardinality} states {list(n.states)}"
            )
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise EvidenceError(f"soft evidence on '{node}' must be finite and non-negative: {arr.tolist()}")
        if np.any(arr.sum(axis=-1) <= 0):
            raise EvidenceError(f"soft evidence on '{node}' is all zero: no state is possible")
        return arr

    def batch(self, rows: Sequence[Evidence]) -> EvidenceBatch:
        """Stack evidence rows that share one pattern (the same hard and soft nodes)."""
        if not rows:
            return EvidenceBatch({}, {}, 0)
        stacked = self._stack(rows)
        if stacked is not None:
            return stacked
        # some row is not valid, or names other nodes: row by row, to say which and why
        encoded = [self.encode_evidence(r) for r in rows]
        hard_keys, soft_keys = set(encoded[0][0]), set(encoded[0][1])
        for h, s in encoded:
            if set(h) != hard_keys or set(s) != soft_keys:
                raise EvidenceError("batched evidence rows must name the same nodes")
        return EvidenceBatch(
            {k: np.array([h[k] for h, _ in encoded], dtype=np.int64) for k in sorted(hard_keys)},
            {k: np.stack([s[k] for _, s in encoded]) for k in sorted(soft_keys)},
            len(rows),
        )

    def _stack(self, rows: Sequence[Evidence]) -> EvidenceBatch | None:
        """:meth:`batch` of rows that all name the same known nodes with valid evidence,
        checked per node over all rows at once; ``None`` when any row is not so."""
        hard_keys, soft_keys = set(rows[0].hard), set(rows[0].soft)
        if not (hard_keys | soft_keys) <= self._by_name.keys():
            return None
        for r in rows:
            if r.hard.keys() != hard_keys or r.soft.keys() != soft_keys:
                return None
        n = len(rows)
        hard: dict[str, np.ndarray] = {}
        for k in sorted(hard_keys):
            index = {s: i for i, s in enumerate(self.node(k).states)}
            try:
                hard[k] = np.array([index[r.hard[k]] for r in rows], dtype=np.int64)
            except (KeyError, TypeError):  # a state index, or no state: row by row
                return None
        soft: dict[str, np.ndarray] = {}
        for k in sorted(soft_keys):
            try:
                arr = np.array([r.soft[k] for r in rows], dtype=float)
            except (TypeError, ValueError):
                return None
            if arr.shape != (n, self.node(k).cardinality) or not (np.isfinite(arr).all() and arr.min() >= 0) \
                    or not arr.sum(axis=1).min() > 0:
                return None
            soft[k] = arr
        return EvidenceBatch(hard, soft, n)

    def joint_probability(self, assignment: Mapping[str, int]) -> float:
        """P(full assignment) from the chain rule (used by brute-force checks)."""
        p = 1.0
        for n in self.nodes:
            idx = tuple(assignment[q] for q in n.parents) + (assignment[n.name],)
            p *= float(n.cpt[idx])
        return p

    @property
    def slice_nodes(self) -> tuple[Node, ...]:
        """The nodes as the file writes them: without a temporal network's virtual
        ``@prev`` and ``@next`` (and with its ``NODE@prev`` parents)."""
        return self.nodes if self.temporal is None else self.temporal.slice_nodes

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "nodes": []}
        if self.temporal is not None:
            t = self.temporal
            out["temporal"] = {"carried": list(t.carried),
                               "initial": {c: np.asarray(t.initial[c]).tolist() for c in t.carried}}
        for n in self.slice_nodes:
            entry: dict[str, Any] = {"name": n.name, "states": list(n.states)}
            if n.parents:
                entry["parents"] = list(n.parents)
            entry["cpt"] = n.cpt.tolist()
            out["nodes"].append(entry)
        if self.effects:
            out["effects"] = [
                {"node": e.node, "gate": dict(e.gate), "behaviors": dict(e.behaviors),
                 **({"weight": e.weight} if e.weight != 1.0 else {})}
                for e in self.effects
            ]
        return out


# -- loading ------------------------------------------------------------------------


def load_bayesnet(path: str | os.PathLike[str]) -> BayesianNetwork:
    """Load and validate a Bayesian network YAML file (a path or ``PACKAGE:NAME``)."""
    path = resolve_model_path(path, error=ModelError)
    doc = load_yaml(path, ModelError)
    refuse_other_kind(doc, KIND_BAYESNET, path, ModelError)
    return bayesnet_from_dict(doc, file=str(path))


#: path -> (the file and every file it extends, each with its mtime and size; the model)
_SHARED: collections.OrderedDict[str, tuple[tuple[tuple[str, int, int], ...], BayesianNetwork]] = \
    collections.OrderedDict()
_SHARED_MAX = 16


def _stamp(path: str | os.PathLike[str]) -> tuple[str, int, int]:
    st = Path(path).stat()
    return str(path), st.st_mtime_ns, st.st_size


def shared_bayesnet(path: str | os.PathLike[str]) -> BayesianNetwork:
    """:func:`load_bayesnet`, parsed once per process while the file and every file it
    ``extends:`` are unchanged (their modification times and sizes; the 16 latest).

    Controllers share the model (nothing modifies a :class:`BayesianNetwork`): a sweep
    builds controllers for every point, and reading the paper's 57 kB network takes
    longer than most of its trials. Worker processes forked after the first load inherit it.
    """
    key = str(path)
    try:
        stamp = _stamp(path)
    except OSError:
        return load_bayesnet(path)  # the loader's error names the file
    hit = _SHARED.get(key)
    if hit is not None:
        try:
            fresh = hit[0][0] == stamp and all(_stamp(p) == (p, m, z) for p, m, z in hit[0][1:])
        except OSError:
            fresh = False
        if fresh:
            _SHARED.move_to_end(key)
            return hit[1]
    with recording_bases() as bases:
        model = load_bayesnet(path)
    try:
        stamps = (stamp, *(_stamp(b) for b in bases))
    except OSError:
        return model
    _SHARED[key] = (stamps, model)
    _SHARED.move_to_end(key)
    while len(_SHARED) > _SHARED_MAX:
        _SHARED.popitem(last=False)
    return model


def _err(msg: str, file: str | None, *key_path: object) -> ModelError:
    return ModelError(msg, file=file, key_path=list(key_path))


def _name(value: Any, file: str | None, *key: object, forbidden: tuple[str, ...] = ()) -> str:
    """A node or state name; the command line gives them as ``--evidence NODE=STATE``, so
    a node name may not contain ``=`` (``forbidden``), nor either have surrounding spaces."""
    problem = name_problem(value, forbidden)
    if problem:
        raise _err(problem, file, *key)
    return value


def _node_key(i: int, name: str | None = None) -> str:
    """``nodes[3] (rain)``: the index locates the node in the file, the name in the model."""
    return f"nodes[{i}]" + (f" ({name})" if name else "")


def bayesnet_from_dict(doc: Any, file: str | None = None) -> BayesianNetwork:
    """Validate a parsed network document and build the model.

    Every error names the file, the key path (``nodes[3].cpt``), and for a bad CPT row
    the parent states of that row.
    """
    if not isinstance(doc, Mapping):
        raise _err(f"a network file must be a mapping with 'nodes', got {type(doc).__name__}", file)
    if EXTENDS_KEY in doc:
        unknown = set(doc) - {"name", "nodes", "effects", "description", "temporal", EXTENDS_KEY,
                              *BAYESNET_EXTEND_KEYS}
        if unknown:
            raise _err(f"unknown key(s) {sorted(map(str, unknown))}", file)
        doc = extend_bayesnet_doc(doc, file, load_bayesnet)
    unknown_top = set(doc) - {"name", "nodes", "effects", "description", "temporal"}
    if unknown_top:
        raise _err(f"unknown key(s) {sorted(map(str, unknown_top))}", file)
    name = doc.get("name", Path(file).stem if file else "network")
    problem = name_problem(name, spaces=True)
    if problem:
        raise _err(problem, file, "name")
    raw_nodes = doc.get("nodes")
    if not isinstance(raw_nodes, list) or not raw_nodes:
        raise _err("must be a non-empty list of nodes", file, "nodes")
    limit("network nodes").check(len(raw_nodes), what="the number of nodes", file=file, key_path="nodes")

    specs: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(raw_nodes):
        if not isinstance(raw, Mapping):
            raise _err(f"a node must be a mapping, got {type(raw).__name__}", file, _node_key(i))
        extra = set(raw) - {"name", "states", "parents", "cpt", "description"}
        if extra:
            raise _err(f"unknown key(s) {sorted(map(str, extra))}", file, _node_key(i))
        nname = _name(raw.get("name"), file, _node_key(i), "name", forbidden=("=",))
        where = _node_key(i, nname)
        if "@" in nname:
            raise _err(f"a node name may not contain '@' (NAME@prev names a carried node's previous tick), "
                       f"got '{nname}'", file, where, "name")
        if nname in seen:
            raise _err(f"duplicate node '{nname}' (first at nodes[{seen[nname]}])", file, where, "name")
        seen[nname] = i
        states = raw.get("states")
        if not isinstance(states, list) or len(states) < 1:
            raise _err("must be a non-empty list of state names", file, where, "states")
        limit("node states").check(len(states), what=f"the number of states of node '{nname}'", file=file,
                                   key_path=f"{where}.states")
        states = [_name(s, file, where, "states", j) for j, s in enumerate(states)]
        first_at: dict[str, int] = {}
        for j, st in enumerate(states):
            if st in first_at:
                raise _err(f"duplicate state '{st}' in node '{nname}' (first at states[{first_at[st]}])",
                           file, where, "states", j)
            first_at[st] = j
        parents = raw.get("parents", []) or []
        if not isinstance(parents, list):
            raise _err("must be a list of node names", file, where, "parents")
        parents = [_name(p, file, where, "parents", j) for j, p in enumerate(parents)]
        if len(set(parents)) != len(parents):
            raise _err(f"a parent is listed twice in node '{nname}'", file, where, "parents")
        if "cpt" not in raw:
            raise _err(f"node '{nname}' has no cpt", file, where)
        specs.append({"i": i, "name": nname, "states": tuple(states), "parents": tuple(parents), "cpt": raw["cpt"]})

    temporal_raw = doc.get("temporal")
    carried: tuple[str, ...] = ()
    initial: dict[str, np.ndarray] = {}
    if temporal_raw is not None:
        carried, initial = parse_temporal(temporal_raw, {s["name"]: s["states"] for s in specs}, file)
    for spec in specs:
        for j, p in enumerate(spec["parents"]):
            if is_prev(p):
                base = p[: -len(PREV_SUFFIX)]
                if base not in carried:
                    why = ("the network has no 'temporal:' section" if temporal_raw is None
                           else f"'{base}' is not in temporal.carried {list(carried)}")
                    raise _err(f"parent '{p}' of node '{spec['name']}' is the previous tick of '{base}', but {why}",
                               file, _node_key(spec["i"], spec["name"]), "parents", j)
                continue
            if p not in seen:
                raise UnknownNameError(
                    f"parent of node '{spec['name']}'", p, seen, file=file,
                    key_path=[_node_key(spec["i"], spec["name"]), "parents", j],
                )
            if p == spec["name"]:
                raise _err(f"node '{p}' is its own parent", file, _node_key(spec["i"], p), "parents", j)

    graph: nx.DiGraph[str] = nx.DiGraph()
    graph.add_nodes_from(seen)
    for spec in specs:
        graph.add_edges_from((p, spec["name"]) for p in spec["parents"] if not is_prev(p))
    try:
        cycle = nx.find_cycle(graph)
    except nx.NetworkXNoCycle:
        cycle = None
    if cycle:
        names = [u for u, _ in cycle] + [cycle[0][0]]
        raise _err("the network has a cycle: " + " -> ".join(names), file, "nodes")

    states_of = {s["name"]: s["states"] for s in specs}
    states_of.update({c + PREV_SUFFIX: states_of[c] for c in carried})
    cells_limit = limit("CPT cells")
    cells = 0
    for spec in specs:
        cells += math.prod(len(states_of[p]) for p in spec["parents"]) * len(spec["states"])
        cells_limit.check(cells, what=f"the number of CPT cells up to node '{spec['name']}'", file=file,
                          key_path=[_node_key(spec["i"], spec["name"]), "cpt"])
    nodes = [
        Node(s["name"], s["states"], s["parents"], _check_cpt(s, states_of, file)) for s in specs
    ]
    model_effects = _parse_effects(doc.get("effects", []), {s["name"]: s["states"] for s in specs}, file)
    if temporal_raw is None:
        return BayesianNetwork(nodes, name=name, effects=model_effects, source=file)
    slice_nodes, temporal = build_slice(nodes, carried, initial, Node)
    return BayesianNetwork(slice_nodes, name=name, effects=model_effects, source=file, temporal=temporal)


def _check_cpt(spec: dict[str, Any], states_of: Mapping[str, tuple[str, ...]], file: str | None) -> np.ndarray:
    key = (_node_key(spec["i"], spec["name"]), "cpt")
    nname = spec["name"]
    expected = tuple(len(states_of[p]) for p in spec["parents"]) + (len(spec["states"]),)
    raw = spec["cpt"]
    culprit = first_non_number(raw)
    try:
        if culprit is not ALL_NUMBERS:
            raise ValueError
        arr = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        got = "" if culprit is ALL_NUMBERS or isinstance(culprit, (Mapping, np.ndarray)) else f", got {culprit!r}"
        if isinstance(culprit, bool):
            got += "; true/false is not a number"
        raise _err(
            f"CPT of node '{nname}' must be nested lists of numbers with shape {list(expected)} "
            f"({_shape_hint(spec, states_of)}){got}",
            file, *key,
        ) from None
    if arr.shape != expected:
        raise _err(
            f"CPT of node '{nname}' has shape {list(arr.shape)}, expected {list(expected)} "
            f"({_shape_hint(spec, states_of)})",
            file, *key,
        )
    for idx in itertools.product(*(range(k) for k in expected[:-1])):
        row = arr[idx]
        label = ", ".join(f"{p}={states_of[p][k]}" for p, k in zip(spec["parents"], idx)) or "(no parents)"
        path = key + tuple(idx)
        if not np.all(np.isfinite(row)):
            raise _err(f"CPT row {label} of node '{nname}' has a non-finite value: {row.tolist()}", file, *path)
        if np.any(row < 0) or np.any(row > 1):
            raise _err(f"CPT row {label} of node '{nname}' has a value outside [0, 1]: {row.tolist()}", file, *path)
        total = float(row.sum())
        if not math.isclose(total, 1.0, abs_tol=ROW_TOLERANCE):
            raise _err(
                f"CPT row {label} of node '{nname}' sums to {total:.9g}, not 1 (tolerance {ROW_TOLERANCE:g})",
                file, *path,
            )
    arr.setflags(write=False)
    return arr


#: what :func:`first_non_number` returns when every leaf is a number
ALL_NUMBERS = object()


def first_non_number(value: Any) -> Any:
    """The first leaf of nested lists (or arrays) that is not a real number -- a string
    such as ``'0.5'``, a boolean, null, a mapping -- which ``np.array(..., dtype=float)``
    would convert or misread; :data:`ALL_NUMBERS` when there is none."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, tuple)):
            stack.extend(reversed(item))
        elif isinstance(item, np.ndarray):
            if item.dtype.kind not in "iuf":
                return item
        elif isinstance(item, (bool, np.bool_)) or not isinstance(item, (int, float, np.integer, np.floating)):
            return item
    return ALL_NUMBERS


def _shape_hint(spec: dict[str, Any], states_of: Mapping[str, tuple[str, ...]]) -> str:
    parts = [f"{p}: {len(states_of[p])} states" for p in spec["parents"]]
    parts.append(f"{spec['name']}: {len(spec['states'])} states")
    return "; ".join(parts)


def _parse_effects(raw: Any, states_of: Mapping[str, tuple[str, ...]], file: str | None) -> list[Effect]:
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise _err("must be a list of effect nodes", file, "effects")
    out: list[Effect] = []
    for i, item in enumerate(raw):
        if not isinstance(item, Mapping):
            raise _err("an effect must be a mapping with node, gate and behaviors", file, "effects", i)
        extra = set(item) - {"node", "gate", "behaviors", "weight", "description"}
        if extra:
            raise _err(f"unknown key(s) {sorted(map(str, extra))}", file, "effects", i)
        node = _name(item.get("node"), file, "effects", i, "node")
        if node not in states_of:
            raise UnknownNameError("effect node", node, states_of, file=file, key_path=["effects", i, "node"])
        gate_raw = item.get("gate", {}) or {}
        if not isinstance(gate_raw, Mapping):
            raise _err("must be a mapping node: state", file, "effects", i, "gate")
        gate = []
        for gnode, gstate in gate_raw.items():
            if gnode not in states_of:
                raise UnknownNameError("gate node", str(gnode), states_of, file=file, key_path=["effects", i, "gate"])
            if gnode == node:
                raise _err(f"the effect node '{node}' gates itself: the gate would fix which of its states wins, "
                           f"so only the module mapped to '{gstate}' could ever get the bias; gate on another node, "
                           f"or map only that state and drop the gate", file, "effects", i, "gate", gnode)
            if not isinstance(gstate, str):  # a list is no gate: the gate holds while ONE state is the likeliest
                raise _err(f"must be one state of gate node '{gnode}', got {gstate!r}{quote_hint(gstate)}", file,
                           "effects", i, "gate", gnode)
            if gstate not in states_of[gnode]:
                raise UnknownNameError(
                    f"state of gate node '{gnode}'", str(gstate), states_of[gnode], file=file,
                    key_path=["effects", i, "gate", gnode],
                )
            gate.append((str(gnode), str(gstate)))
        behaviors = item.get("behaviors")
        if not isinstance(behaviors, Mapping) or not behaviors:
            raise _err("must map some states of the effect node to modules", file, "effects", i, "behaviors")
        mapping: dict[str, str | None] = {}
        for state, module in behaviors.items():
            if not isinstance(state, str):
                raise _err(f"must map state names of node '{node}' to modules, got the key {state!r}"
                           f"{quote_hint(state)}", file, "effects", i, "behaviors")
            if state not in states_of[node]:
                raise UnknownNameError(
                    f"state of effect node '{node}'", str(state), states_of[node], file=file,
                    key_path=["effects", i, "behaviors"],
                )
            if module is not None and not isinstance(module, str):
                raise _err(f"must be a module name or null, got {module!r}", file, "effects", i, "behaviors", state)
            mapping[str(state)] = module
        weight = item.get("weight", 1.0)
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight):
            raise _err(f"must be a finite number (negative suppresses), got {weight!r}", file, "effects", i, "weight")
        if abs(weight) > PARAMETER_SCALE:  # β = weight · ξ enters every activation: it must stay finite
            raise _err(f"must lie in [-{PARAMETER_SCALE:g}, {PARAMETER_SCALE:g}], got {weight!r}", file, "effects", i,
                       "weight")
        out.append(Effect(node, tuple(gate), mapping, float(weight)))
    return out


# the paper's β lives in its own module; these names stay importable from here
from .bias import compute_bias, gate_holds  # noqa: E402
