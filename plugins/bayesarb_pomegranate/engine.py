"""An :class:`~bayesarb.interfaces.InferenceEngine` on pomegranate 1.x.

How our model becomes a pomegranate ``BayesianNetwork``:

* every node with two or more states becomes a ``Categorical`` (a root) or a
  ``ConditionalCategorical`` whose probability tensor is our CPT, shape
  ``(*parent cardinalities, own cardinality)``. pomegranate orders a child's axes by the
  order in which its edges are *added*, so edges are added in our ``parents`` order —
  a different order silently builds another model (``tests/test_pomegranate_engine.py``
  checks this against brute force with an asymmetric CPT);
* a node with a single state is always in that state and tells its children nothing
  (each of their CPT rows puts probability 1 on it), so it is left out and its axis is
  dropped from the children's CPTs;
* soft evidence (a likelihood vector ``l`` over ``x``'s states) becomes a *virtual
  evidence* child ``v`` of ``x``, observed in a fixed state. For one row, ``P(v=0 | x) =
  l(x) / max(l)`` and ``P(v=1 | x) = 1 - P(v=0 | x)``; observing ``v=0`` multiplies the
  posterior by ``l``, which is exactly soft evidence. A batch of ``m`` rows shares one
  model, so the virtual child gets ``m + 1`` states: row ``r`` observes state ``r`` whose
  column is ``c · l_r(x) / max(l_r)``, the last state takes the rest of each row's mass,
  and ``c`` keeps every row of the table a distribution. The virtual nodes' tables are
  written into pomegranate's factor graph before each call: pomegranate copies a
  distribution into its factor graph when the network is built, so changing the
  distribution afterwards would have no effect.

Inference is pomegranate's loopy belief propagation (``predict_proba``), one call for a
whole batch. Its defaults stop early (at most 20 iterations, or when the marginals change
by less than ``tol`` in KL divergence), which is not enough for deep polytrees; here
``max_iter`` defaults to the longest path of the factor graph, after which belief
propagation is exact on a polytree, and to at least 50 on a network with loops.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np

from bayesarb.bayesnet import BayesianNetwork, Evidence, EvidenceBatch
from bayesarb.errors import EvidenceError, ImpossibleEvidenceError, InputError, ModelError, did_you_mean
from bayesarb.interfaces import InferenceEngine

__all__ = ["PomegranateEngine", "OPTIONS"]

#: option name -> what it means (``bayesarb engines compare`` and the docs list them)
OPTIONS: dict[str, str] = {
    "max_iter": "belief-propagation iterations at most (default: enough for any polytree, >= 50 with loops)",
    "tol": "stop when the marginals' KL change falls below this (default 0: run until they stop changing)",
    "max_batch": "rows per predict_proba call when a batch has soft evidence (default 256)",
}

_LOOPY_MIN_ITER = 50


@dataclass
class _Virtual:
    """The virtual-evidence child of one soft-evidence node inside a built network."""

    column: int
    factor: Any  # pomegranate JointCategorical inside the factor graph
    marginal: Any  # pomegranate Categorical (the factor graph's marginal node)


@dataclass
class _Built:
    """One pomegranate network for one set of soft-evidence nodes."""

    network: Any
    virtuals: dict[str, _Virtual]
    n_columns: int


def _torch_modules() -> tuple[Any, Any, Any, Any]:
    """Import torch and pomegranate on first use (they take seconds to import)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import torch
        from pomegranate.bayesian_network import BayesianNetwork as PgBayesianNetwork
        from pomegranate.distributions import Categorical, ConditionalCategorical
    return torch, PgBayesianNetwork, Categorical, ConditionalCategorical


class PomegranateEngine(InferenceEngine):
    """Posterior marginals by pomegranate's loopy belief propagation (approximate).

    Options: ``max_iter`` (int ≥ 1), ``tol`` (float ≥ 0), ``max_batch`` (int ≥ 1); see
    :data:`OPTIONS`. The built pomegranate model is cached per set of soft-evidence nodes.
    """

    name = "pomegranate"
    exact = False

    def __init__(self, model: BayesianNetwork, **options: Any) -> None:
        if model.temporal is not None:
            raise ModelError(
                f"network '{model.name}' is temporal (temporal.carried: {', '.join(model.temporal.carried)}); "
                "the pomegranate engine is loopy belief propagation, not exact, and does not filter "
                "temporal networks (its marginals are not the joint over the carried nodes a tick must "
                "pass on): use the exact engine", file=model.source)
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise InputError(
                f"unknown option '{unknown[0]}' for engine 'pomegranate'"
                f"{did_you_mean(unknown[0], OPTIONS)}; known: {', '.join(OPTIONS)}",
                key_path="options",
            )
        max_iter = options.get("max_iter")
        if max_iter is not None and (isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1):
            raise InputError(f"max_iter must be an integer >= 1, got {max_iter!r}", key_path="options.max_iter")
        tol = options.get("tol", 0.0)
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol >= 0 or not math.isfinite(tol):
            raise InputError(f"tol must be a finite number >= 0, got {tol!r}", key_path="options.tol")
        max_batch = options.get("max_batch", 256)
        if isinstance(max_batch, bool) or not isinstance(max_batch, int) or max_batch < 1:
            raise InputError(f"max_batch must be an integer >= 1, got {max_batch!r}", key_path="options.max_batch")
        super().__init__(model, **options)

        # Nodes with one state are left out of the pomegranate model (see the module doc).
        self._kept = [n.name for n in model.nodes if n.cardinality > 1]
        self._column = {name: i for i, name in enumerate(self._kept)}
        self.is_polytree = bool(
            nx.is_forest(model.graph.to_undirected(as_view=True))
        )
        self.max_iter = int(max_iter) if max_iter is not None else self._default_max_iter()
        self.tol = float(tol)
        self.max_batch = int(max_batch)
        self._built: dict[frozenset[str], _Built] = {}
        #: predict_proba calls made so far by this engine
        self.calls = 0

    # -- public API -----------------------------------------------------------------
    @property
    def metadata(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "exact": self.exact,
            "algorithm": "loopy belief propagation",
            "max_iter": self.max_iter,
            "tol": self.tol,
            "max_batch": self.max_batch,
            "polytree": self.is_polytree,
        }

    def posteriors(self, evidence: Evidence | None = None) -> dict[str, np.ndarray]:
        hard, soft = self.model.encode_evidence(evidence)
        batch = EvidenceBatch(
            {k: np.array([v], dtype=np.int64) for k, v in hard.items()},
            {k: v[None, :] for k, v in soft.items()},
            1,
        )
        out = self._query(batch, single=True)
        return {name: arr[0] for name, arr in out.items()}

    def posteriors_batch(self, batch: EvidenceBatch) -> dict[str, np.ndarray]:
        for name, arr in batch.hard.items():
            node = self.model.node(name)
            arr = np.asarray(arr)
            if arr.size and (arr.min() < 0 or arr.max() >= node.cardinality):
                raise EvidenceError(
                    f"hard evidence on '{name}' has a state index outside 0..{node.cardinality - 1}"
                )
        soft = {name: self.model.check_likelihood(name, arr, batch=True) for name, arr in batch.soft.items()}
        batch = EvidenceBatch(dict(batch.hard), soft, batch.size)
        if batch.size == 0:
            return {n.name: np.zeros((0, n.cardinality)) for n in self.model.nodes}
        if not soft or batch.size <= self.max_batch:
            return self._query(batch, single=False)
        parts = []
        for start in range(0, batch.size, self.max_batch):
            stop = min(batch.size, start + self.max_batch)
            part = EvidenceBatch(
                {k: np.asarray(v)[start:stop] for k, v in batch.hard.items()},
                {k: v[start:stop] for k, v in soft.items()},
                stop - start,
            )
            try:
                parts.append(self._query(part, single=False))
            except ImpossibleEvidenceError as exc:
                raise ImpossibleEvidenceError(str(exc).replace("row ", f"row {start}+", 1)) from None
        return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}

    # -- building -------------------------------------------------------------------
    def _default_max_iter(self) -> int:
        """Iterations after which belief propagation has reached every node of a polytree.

        One pomegranate iteration moves information from a variable through one factor
        to the factor's other variables, so the longest shortest path of the graph
        linking variables that share a factor (the moral graph), plus one for a virtual
        evidence child at each end, is enough on a polytree.
        """
        moral: nx.Graph[str] = nx.Graph()
        moral.add_nodes_from(self._kept)
        for n in self.model.nodes:
            family = [q for q in (*n.parents, n.name) if q in self._column]
            moral.add_edges_from((a, b) for i, a in enumerate(family) for b in family[i + 1:])
        longest = max((nx.diameter(moral.subgraph(c)) for c in nx.connected_components(moral)), default=0)
        need = longest + 3
        return need if self.is_polytree else max(need, _LOOPY_MIN_ITER)

    def _network_for(self, soft_nodes: frozenset[str]) -> _Built:
        built = self._built.get(soft_nodes)
        if built is None:
            built = self._build(soft_nodes)
            self._built[soft_nodes] = built
        return built

    def _build(self, soft_nodes: frozenset[str]) -> _Built:
        torch, PgNetwork, Categorical, ConditionalCategorical = _torch_modules()
        dists: dict[str, Any] = {}
        edges: list[tuple[Any, Any]] = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for node in self.model.nodes:
                if node.name not in self._column:
                    continue
                kept_parents = [p for p in node.parents if p in self._column]
                # Drop the axes of one-state parents (index 0), keep the others in order.
                index = tuple(
                    slice(None) if p in self._column else 0 for p in node.parents
                ) + (slice(None),)
                cpt = np.ascontiguousarray(node.cpt[index], dtype=np.float64)
                tensor = torch.tensor(cpt, dtype=torch.float64)
                if kept_parents:
                    dists[node.name] = ConditionalCategorical([tensor])
                else:
                    dists[node.name] = Categorical(tensor[None, :])
            for node in self.model.nodes:
                # Edge order = CPT axis order in pomegranate: follow our parents order.
                edges.extend(
                    (dists[p], dists[node.name]) for p in node.parents if p in self._column and node.name in self._column
                )
            virtual_dists: dict[str, Any] = {}
            for name in sorted(soft_nodes):
                k = self.model.node(name).cardinality
                placeholder = torch.full((k, 2), 0.5, dtype=torch.float64)
                virtual_dists[name] = ConditionalCategorical([placeholder])
                edges.append((dists[name], virtual_dists[name]))
            order = [dists[n] for n in self._kept] + [virtual_dists[n] for n in sorted(soft_nodes)]
            network = PgNetwork(order, edges, max_iter=self.max_iter, tol=self.tol)
            graph = network._factor_graph
            # pomegranate's marginal nodes start as float32 uniform vectors; float64
            # keeps the messages in double precision.
            for marginal in graph.marginals:
                k = marginal.probs.shape[-1]
                marginal.probs = torch.nn.Parameter(
                    torch.full((1, k), 1.0 / k, dtype=torch.float64), requires_grad=False
                )
        virtuals = {
            name: _Virtual(
                column=len(self._kept) + i,
                factor=network._factor_mapping[virtual_dists[name]],
                marginal=network._marginal_mapping[virtual_dists[name]],
            )
            for i, name in enumerate(sorted(soft_nodes))
        }
        return _Built(network, virtuals, len(order))

    # -- querying -------------------------------------------------------------------
    def _query(self, batch: EvidenceBatch, *, single: bool) -> dict[str, np.ndarray]:
        model = self.model
        n = batch.size
        soft_kept = {k: v for k, v in batch.soft.items() if k in self._column}
        built = self._network_for(frozenset(soft_kept))
        torch = _torch_modules()[0]

        values = np.zeros((n, built.n_columns), dtype=np.int64)
        mask = np.zeros((n, built.n_columns), dtype=bool)
        for name, states in batch.hard.items():
            if name in self._column:
                values[:, self._column[name]] = np.asarray(states, dtype=np.int64)
                mask[:, self._column[name]] = True
        for name, likelihood in soft_kept.items():
            virtual = built.virtuals[name]
            table = _virtual_table(np.asarray(likelihood, dtype=np.float64))
            # Written into the factor graph itself: see the module docstring.
            virtual.factor.probs = torch.nn.Parameter(torch.from_numpy(table), requires_grad=False)
            m = table.shape[1]
            virtual.marginal.probs = torch.nn.Parameter(
                torch.full((1, m), 1.0 / m, dtype=torch.float64), requires_grad=False
            )
            values[:, virtual.column] = np.arange(n)
            mask[:, virtual.column] = True

        with warnings.catch_warnings():
            # MaskedTensor warns that it is a prototype on every creation.
            warnings.simplefilter("ignore")
            data = torch.masked.MaskedTensor(torch.from_numpy(values), torch.from_numpy(mask))
            network = built.network
            network._factor_graph.max_iter = self.max_iter
            network._factor_graph.tol = self.tol
            with torch.no_grad():
                result = network.predict_proba(data)
            self.calls += 1
            marginals = [t.detach().to(torch.float64).numpy() for t in result[: len(self._kept)]]

        out: dict[str, np.ndarray] = {}
        for node in model.nodes:
            if node.name not in self._column:
                out[node.name] = np.ones((n, 1))
                continue
            probs = np.array(marginals[self._column[node.name]], dtype=np.float64).reshape(n, node.cardinality)
            out[node.name] = probs
        self._check_rows(out, batch, single=single)
        for name, states in batch.hard.items():
            onehot = np.zeros((n, model.node(name).cardinality))
            onehot[np.arange(n), np.asarray(states, dtype=np.int64)] = 1.0
            out[name] = onehot
        return out

    def _check_rows(self, out: Mapping[str, np.ndarray], batch: EvidenceBatch, *, single: bool) -> None:
        """Belief propagation turns zero-probability evidence into 0/0; report it by row."""
        bad = np.zeros(batch.size, dtype=bool)
        for probs in out.values():
            bad |= ~np.all(np.isfinite(probs), axis=1)
            bad |= np.abs(probs.sum(axis=1) - 1.0) > 1e-6
        for name, states in batch.hard.items():
            if name in self._column:
                p = out[name][np.arange(batch.size), np.asarray(states, dtype=np.int64)]
                bad |= ~(p > 0.5)
        if bad.any():
            row = int(np.argmax(bad))
            where = "the evidence" if single else f"evidence row {row}"
            raise ImpossibleEvidenceError(f"{where} has probability zero under network '{self.model.name}'")


def _virtual_table(likelihood: np.ndarray) -> np.ndarray:
    """``P(v | x)`` for a batch of likelihood rows ``(m, k)`` -> table ``(k, m + 1)``.

    Column ``r < m`` is proportional to row ``r`` (scaled by its maximum); the last
    column is what remains, so every row of the table sums to 1.
    """
    scaled = likelihood / likelihood.max(axis=1, keepdims=True)  # (m, k), max 1 per row
    columns = scaled.T  # (k, m)
    c = 1.0 / columns.sum(axis=1).max()
    table = np.empty((columns.shape[0], columns.shape[1] + 1), dtype=np.float64)
    table[:, :-1] = c * columns
    table[:, -1] = np.clip(1.0 - table[:, :-1].sum(axis=1), 0.0, 1.0)
    return table
