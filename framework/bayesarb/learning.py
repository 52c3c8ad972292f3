"""Learning a Bayesian network's CPTs from data: maximum a posteriori counts with
Dirichlet pseudo-counts, and expectation–maximisation (EM) for families that are not
fully observed, with the E-step's posteriors from an inference engine.

Data are :class:`~bayesarb.bayesnet.EvidenceBatch` groups, one per evidence pattern:
hard evidence is an observed state (a node whose true state is known in that row),
soft evidence a likelihood vector ``λ(x) = P(observation | x)`` exactly as in inference
(virtual evidence), and a node with neither is hidden in that row.

**The objective.** For parameters θ the data's log-likelihood is
``Σ_rows log P_θ(e_row)`` with ``P_θ(e) = Σ_x P_θ(x) Π_soft λ(x_s)`` over the assignments
``x`` that agree with the row's hard evidence. The prior is Dirichlet with pseudo-counts
``α[u, x] = ESS · P_0(u, x)`` (BDe: ``P_0`` the starting network, or uniform for BDeu), an
*equivalent sample size* of ESS imaginary rows. EM maximises
``log-likelihood + Σ α log θ``; each iteration's value of it never decreases (with
ESS = 0 it is the log-likelihood itself).

**E-step.** The expected count of a family ``(u, x)`` is ``Σ_rows P_θ(u, x | e_row)``. The
engine gives node marginals, so the joint of a family's unobserved members is built by
the chain rule: ``P(w1, w2 | e) = P(w1 | e) · P(w2 | w1, e)``, each factor a batched
query with the earlier members added as hard evidence (rows of probability zero are
dropped, so every query is possible). A family with at most one unobserved member needs
only the one query per row. When a family's unobserved members are all the unobserved
nodes that matter in a group, ``P(e, W = w)`` is a product of CPT entries and
likelihoods for every configuration ``w``: the joint is that product normalised, with no
inference (the paper network's ``position_of_obstacles`` over ``distance0..7``).

**Barren nodes.** Each group is answered by an engine on the evidence nodes and their
ancestors only; a node outside that part sums out of ``P(e)``, so its rows there add
nothing to its counts (EM on the pruned network is EM on the same likelihood).

**Log-likelihood.** ``P(e) = P(z, e) / P(z_U | e)`` for any completion ``z`` of the
evidence with ``P(z_U | e) > 0``: the numerator is a product of CPT entries and
likelihoods, the denominator a chain of engine queries over the unobserved nodes ``U``
that matter (nodes with no evidence on them or below them sum out to 1 and are left out).

No library we checked fits CPTs from soft evidence: pomegranate's ``BayesianNetwork.fit``
takes complete integer data (no hidden values, no likelihood vectors) and infers by loopy
belief propagation, which is not exact; pgmpy's and pyAgrum's EM learners take missing
values but not virtual evidence. So EM is written here, around the exact engine.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .bayesnet import BayesianNetwork, EvidenceBatch, Node
from .errors import ImpossibleEvidenceError, InputError

__all__ = [
    "Prior",
    "LearnResult",
    "Iteration",
    "learn",
    "expected_counts",
    "log_likelihood",
    "pseudo_counts",
    "with_cpts",
    "relevant_nodes",
    "relevant_model",
    "forward_sample",
]

EngineFactory = Callable[[BayesianNetwork], Any]


@dataclass(frozen=True)
class Prior:
    """Dirichlet pseudo-counts: ``ess`` imaginary rows distributed as the starting
    network (``mean="network"``, BDe) or uniformly (``mean="uniform"``, BDeu)."""

    ess: float = 10.0
    mean: str = "network"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ess) and self.ess >= 0):
            raise InputError(f"the prior's equivalent sample size must be a finite number >= 0, got {self.ess!r}")
        if self.mean not in ("network", "uniform"):
            raise InputError(f"the prior's mean must be 'network' or 'uniform', got {self.mean!r}")


@dataclass
class Iteration:
    """One EM iteration: the values for the parameters its E-step used."""

    index: int
    log_likelihood: float
    objective: float
    seconds: float


@dataclass
class LearnResult:
    model: BayesianNetwork
    learned: list[str]
    kept: list[str]
    ticks: int
    iterations: list[Iteration] = field(default_factory=list)
    em: bool = False
    converged: bool = True
    log_likelihood: float | None = None  # of the data under the learned CPTs (EM only)
    objective: float | None = None
    warnings: list[str] = field(default_factory=list)
    unseen_rows: dict[str, int] = field(default_factory=dict)


# -- small helpers ---------------------------------------------------------------------


def family(model: BayesianNetwork, name: str) -> tuple[str, ...]:
    """The family of a node: its parents in order, then the node (the CPT's axes)."""
    node = model.node(name)
    return node.parents + (name,)


def with_cpts(model: BayesianNetwork, cpts: Mapping[str, np.ndarray], description: str | None = None) -> BayesianNetwork:
    """A copy of ``model`` with some CPTs replaced (effects and name kept)."""
    nodes = []
    for n in model.nodes:
        if n.name in cpts:
            arr = np.array(cpts[n.name], dtype=float)
            arr.setflags(write=False)
            nodes.append(Node(n.name, n.states, n.parents, arr))
        else:
            nodes.append(n)
    return BayesianNetwork(nodes, name=model.name, effects=model.effects, source=model.source)


def relevant_nodes(model: BayesianNetwork, evidence_nodes: set[str]) -> set[str]:
    """Nodes with evidence on themselves or a descendant; the others are barren (they
    sum out to 1 in ``P(e)`` and their posterior is their prior given their parents)."""
    import networkx as nx  # already loaded by the network module

    out: set[str] = set()
    for name in evidence_nodes:
        if name not in out:
            out.add(name)
            out |= nx.ancestors(model.graph, name)
    return out


def _flat_index(model: BayesianNetwork, fam: Sequence[str], values: Sequence[np.ndarray]) -> np.ndarray:
    """Row-major index into a family table from per-member state arrays."""
    cards = [model.node(v).cardinality for v in fam]
    return np.ravel_multi_index(tuple(np.asarray(v, dtype=np.intp) for v in values), cards)


def _subset(batch: EvidenceBatch, rows: np.ndarray, extra_hard: Mapping[str, np.ndarray]) -> EvidenceBatch:
    hard = {k: v[rows] for k, v in batch.hard.items()}
    hard.update(extra_hard)
    soft = {k: v[rows] for k, v in batch.soft.items() if k not in extra_hard}
    return EvidenceBatch(hard, soft, int(rows.size))


class _Engines:
    """Engines for one parameter setting, one per relevant part of the network (built on
    first use)."""

    def __init__(self, model: BayesianNetwork, factory: EngineFactory) -> None:
        self.model = model
        self.factory = factory
        self._built: dict[frozenset[str], tuple[BayesianNetwork, Any]] = {}

    def part(self, relevant: set[str]) -> tuple[BayesianNetwork, Any]:
        key = frozenset(relevant)
        got = self._built.get(key)
        if got is None:
            sub = relevant_model(self.model, relevant) if len(relevant) < len(self.model) else self.model
            got = self._built[key] = (sub, self.factory(sub))
        return got


def _evidence_nodes(batch: EvidenceBatch) -> set[str]:
    return set(batch.hard) | set(batch.soft)


def _complete_log_prob(model: BayesianNetwork, nodes: Sequence[str], z: Mapping[str, np.ndarray],
                       soft: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """``log Π_{nodes} θ(z_x | z_pa) + Σ_soft log λ(z_s)`` per row."""
    total = np.zeros(n)
    with np.errstate(divide="ignore"):
        for name in nodes:
            node = model.node(name)
            total += np.log(node.cpt[tuple(z[v] for v in node.parents + (name,))])
        rows = np.arange(n)
        for name, lam in soft.items():
            total += np.log(lam[rows, z[name]])
    return total


def _log_evidence(engines: _Engines, batch: EvidenceBatch, base: Mapping[str, np.ndarray] | None = None,
                  where: str = "the data") -> np.ndarray:
    """``log P(e_row)`` per row, as ``log P(z, e) - log P(z_U | e)``: ``z`` completes the
    evidence with, node after node of the unobserved relevant nodes ``U``, the most
    probable state given the evidence and the states chosen so far (so every factor of
    the chain is positive). With nothing unobserved it is a product of CPT entries."""
    relevant = relevant_nodes(engines.model, _evidence_nodes(batch))
    if not relevant:
        return np.zeros(batch.size)
    sub, engine = engines.part(relevant)
    order = list(sub.topological_order)
    hidden = [n for n in order if n not in batch.hard]
    z: dict[str, np.ndarray] = {k: np.asarray(v, dtype=np.int64) for k, v in batch.hard.items()}
    log_cond = np.zeros(batch.size)
    rows = np.arange(batch.size)
    for j, name in enumerate(hidden):
        if j == 0:
            post = base if base is not None else _posteriors(engine, batch, where)
        else:
            post = _posteriors(engine, _subset(batch, rows, {h: z[h] for h in hidden[:j]}), where)
        p = post[name]
        state = np.argmax(p, axis=1)
        z[name] = state.astype(np.int64)
        log_cond += np.log(p[rows, state])
    return _complete_log_prob(sub, order, z, batch.soft, batch.size) - log_cond


def _posteriors(engine: Any, batch: EvidenceBatch, where: str) -> Mapping[str, np.ndarray]:
    try:
        return engine.posteriors_batch(batch)
    except ImpossibleEvidenceError as exc:
        raise InputError(f"{where}: {exc}") from None


class _Chain:
    """The chain rule over an ordered list of unobserved nodes of one evidence group:
    level ``j`` holds every (row, states of the first ``j`` nodes) of positive
    probability, its weight ``P(w_<j | e)`` and the engine's posteriors given ``e`` and
    ``w_<j`` (zero-probability prefixes are dropped, so every query is possible)."""

    Level = tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, Mapping[str, np.ndarray]]

    def __init__(self, engine: Any, batch: EvidenceBatch, base: Mapping[str, np.ndarray]) -> None:
        self.engine = engine
        self.batch = batch
        self.levels: dict[tuple[str, ...], _Chain.Level] = {(): (np.arange(batch.size), {}, np.ones(batch.size), base)}

    def level(self, prefix: tuple[str, ...]) -> "_Chain.Level":
        got = self.levels.get(prefix)
        if got is not None:
            return got
        rows0, assign0, weight0, post0 = self.level(prefix[:-1])
        node = prefix[-1]
        p = post0[node]
        rr, ss = np.nonzero(p > 0)
        rows = rows0[rr]
        assign = {a: v[rr] for a, v in assign0.items()}
        assign[node] = ss.astype(np.int64)
        weight = weight0[rr] * p[rr, ss]
        post = self.engine.posteriors_batch(_subset(self.batch, rows, assign)) if rows.size else {}
        self.levels[prefix] = got = (rows, assign, weight, post)
        return got


def _chain_table(model: BayesianNetwork, chain: _Chain, name: str, hidden: Sequence[str]) -> np.ndarray:
    """``Σ_rows P(family | e_row)`` by the chain rule over the unobserved members."""
    batch = chain.batch
    fam = family(model, name)
    cards = [model.node(v).cardinality for v in fam]
    out = np.zeros(int(np.prod(cards)))
    order = tuple(sorted(hidden, key=model.index.__getitem__))
    rows, assign, weight, post = chain.level(order[:-1])
    if rows.size:
        last = order[-1]
        p = post[last] * weight[:, None]
        k = p.shape[1]
        values = [np.tile(np.arange(k), rows.size) if v == last else
                  np.repeat(assign[v] if v in assign else batch.hard[v][rows], k) for v in fam]
        out += np.bincount(_flat_index(model, fam, values), weights=p.ravel(), minlength=out.size)
    return out.reshape(cards)


#: rows × configurations scored at once when a family's joint is enumerated (bounds memory)
ENUMERATION_CHUNK = 1 << 18


def _enumerated_table(model: BayesianNetwork, batch: EvidenceBatch, name: str,
                      hidden: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """When a family's unobserved members are the only unobserved nodes that matter,
    ``P(e, W = w)`` is a product of CPT entries and likelihoods for every configuration
    ``w``: no inference. Returns ``Σ_rows P(family | e_row)`` and ``log P(e_row)``."""
    fam = family(model, name)
    cards = [model.node(v).cardinality for v in fam]
    out = np.zeros(int(np.prod(cards)))
    relevant = relevant_nodes(model, _evidence_nodes(batch))
    order = [v for v in model.topological_order if v in relevant]
    hcards = [model.node(v).cardinality for v in hidden]
    configs = np.array(list(np.ndindex(*hcards)), dtype=np.int64)
    c = configs.shape[0]
    n = batch.size
    log_e = np.empty(n)
    step = max(1, ENUMERATION_CHUNK // c)
    for lo in range(0, n, step):
        rows = np.arange(lo, min(n, lo + step))
        r = np.repeat(rows, c)
        z = {k: v[r] for k, v in batch.hard.items()}
        z.update({v: np.tile(configs[:, j], rows.size) for j, v in enumerate(hidden)})
        soft = {k: v[r] for k, v in batch.soft.items()}
        score = _complete_log_prob(model, order, z, soft, r.size).reshape(rows.size, c)
        top = score.max(axis=1, keepdims=True)
        safe = np.where(np.isfinite(top), top, 0.0)
        w = np.exp(score - safe)
        total = w.sum(axis=1, keepdims=True)
        with np.errstate(divide="ignore"):
            log_e[rows] = (np.log(total) + safe)[:, 0]
        w = w / np.where(total > 0, total, 1.0)
        out += np.bincount(_flat_index(model, fam, [z[v] for v in fam]), weights=w.ravel(), minlength=out.size)
    return out.reshape(cards), log_e


def relevant_model(model: BayesianNetwork, relevant: set[str]) -> BayesianNetwork:
    """The network restricted to ``relevant`` (an ancestral set): exactly the same
    posteriors and ``P(e)`` for evidence inside it, with the barren nodes removed."""
    nodes = [n for n in model.nodes if n.name in relevant]
    return BayesianNetwork(nodes, name=model.name, source=model.source)


def expected_counts(model: BayesianNetwork, engine_factory: EngineFactory, groups: Sequence[EvidenceBatch],
                    nodes: Sequence[str], *, where: str = "the data",
                    likelihood: bool = True) -> tuple[dict[str, np.ndarray], float]:
    """Expected family counts of ``nodes`` and the data's log-likelihood under ``model``.

    Each evidence group is answered by an engine built on the part of the network its
    evidence can reach (the evidence nodes and their ancestors). A node outside that part
    is barren there: ``P(e)`` does not depend on its CPT, so those rows add nothing to its
    counts (EM on the pruned network is EM on the same likelihood). Groups whose learned
    families and relevant nodes are all observed need no engine query at all.
    """
    counts = {n: np.zeros(model.node(n).cpt.shape) for n in nodes}
    total = 0.0
    engines = _Engines(model, engine_factory)
    for batch in groups:
        if batch.size == 0:
            continue
        relevant = relevant_nodes(model, _evidence_nodes(batch))
        unobserved = {v for v in relevant if v not in batch.hard}
        mine = [n for n in nodes if n in relevant]
        hidden_in = {n: [v for v in family(model, n) if v not in batch.hard] for n in mine}
        log_e = None
        for n in mine:
            if len(hidden_in[n]) > 1 and set(hidden_in[n]) == unobserved:
                table, log_e = _enumerated_table(model, batch, n, hidden_in[n])
                counts[n] += table
        engine_needed = any(h and not (len(h) > 1 and set(h) == unobserved) for h in hidden_in.values())
        engine_needed = engine_needed or (likelihood and log_e is None and bool(unobserved))
        base = None
        chain = None
        if engine_needed:
            sub, engine = engines.part(relevant)
            base = _posteriors(engine, batch, where)
            chain = _Chain(engine, batch, base)
        for n in mine:
            h = hidden_in[n]
            if not h:
                idx = _flat_index(model, family(model, n), [batch.hard[v] for v in family(model, n)])
                counts[n] += np.bincount(idx, minlength=counts[n].size).reshape(counts[n].shape)
            elif not (len(h) > 1 and set(h) == unobserved):
                assert chain is not None
                counts[n] += _chain_table(model, chain, n, h)
        if not likelihood:
            continue
        if log_e is None:
            log_e = _log_evidence(engines, batch, base, where)
        if not np.all(np.isfinite(log_e)):
            bad = np.flatnonzero(~np.isfinite(log_e))
            raise InputError(f"{where}: {bad.size} row(s) have probability zero under network "
                             f"'{model.name}' (first: row {int(bad[0])} of its evidence group)")
        total += float(log_e.sum())
    return counts, total


def log_likelihood(model: BayesianNetwork, engine_factory: EngineFactory, groups: Sequence[EvidenceBatch], *,
                   where: str = "the data") -> float:
    """``Σ_rows log P(e_row)`` under ``model``."""
    return expected_counts(model, engine_factory, groups, [], where=where)[1]


def pseudo_counts(start: BayesianNetwork, engine_factory: EngineFactory, nodes: Sequence[str],
                  prior: Prior) -> dict[str, np.ndarray]:
    """``α = ESS · P_0(u, x)``: the starting network's family joints (BDe) or uniform (BDeu)."""
    out: dict[str, np.ndarray] = {}
    if prior.mean == "uniform":
        for n in nodes:
            shape = start.node(n).cpt.shape
            out[n] = np.full(shape, prior.ess / float(np.prod(shape)))
        return out
    if prior.ess == 0:
        return {n: np.zeros(start.node(n).cpt.shape) for n in nodes}
    engine = engine_factory(start)
    empty = EvidenceBatch({}, {}, 1)
    chain = _Chain(engine, empty, engine.posteriors_batch(empty))
    for n in nodes:
        out[n] = prior.ess * _chain_table(start, chain, n, family(start, n))
    return out


def _objective(model: BayesianNetwork, alpha: Mapping[str, np.ndarray], ll: float) -> float:
    total = ll
    for name, a in alpha.items():
        cpt = model.node(name).cpt
        mask = a > 0
        with np.errstate(divide="ignore"):
            total += float(np.sum(a[mask] * np.log(cpt[mask])))
    return total


def _maximise(model: BayesianNetwork, counts: Mapping[str, np.ndarray], alpha: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The M-step: ``θ[u, :] ∝ N[u, :] + α[u, :]``; a row with nothing keeps its values."""
    out = {}
    for name, n in counts.items():
        a = n + alpha[name]
        sums = a.sum(axis=-1, keepdims=True)
        old = model.node(name).cpt
        out[name] = np.where(sums > 0, a / np.where(sums > 0, sums, 1.0), old)
    return out


def learn(start: BayesianNetwork, groups: Sequence[EvidenceBatch], engine_factory: EngineFactory, *,
          learn_nodes: Sequence[str] | None = None, prior: Prior = Prior(), max_iterations: int = 50,
          tolerance: float = 1e-6, on_iteration: Callable[[Iteration], None] | None = None) -> LearnResult:
    """Fit the CPTs of ``learn_nodes`` (default: every node) of ``start`` to the data.

    Families that every row observes are counted in one pass; otherwise EM runs from
    ``start`` until the objective gains less than ``tolerance`` per row or
    ``max_iterations`` is reached.
    """
    names = list(start.node_names) if learn_nodes is None else list(learn_nodes)
    kept = [n for n in start.node_names if n not in names]
    ticks = sum(b.size for b in groups)
    warnings: list[str] = []

    informed: set[str] = set()
    for b in groups:
        if b.size:
            informed |= relevant_nodes(start, set(b.hard) | set(b.soft))
    for n in names:
        if n not in informed:
            warnings.append(f"node '{n}' is never observed and nothing observed depends on it: "
                            f"the data say nothing about its CPT, which stays as the prior gives it")

    em = False
    for b in groups:
        if b.size:
            rel = relevant_nodes(start, set(b.hard) | set(b.soft))
            em = em or any(v not in b.hard for n in names if n in rel for v in family(start, n))
    alpha = pseudo_counts(start, engine_factory, names, prior)
    model = start
    iterations: list[Iteration] = []
    converged = True
    # fully observed families need only counts; EM needs P(e) > 0 under the start
    ll: float | None  # the log-likelihood and objective: None when the fit needs neither
    obj: float | None
    counts, ll = expected_counts(model, engine_factory, groups, names, likelihood=em,
                                 where="the starting network on the traces (EM starts from it)")
    obj = _objective(model, alpha, ll)
    if em:
        converged = False
        for i in range(max_iterations):
            started = time.perf_counter()
            new = _maximise(model, counts, alpha)
            model = with_cpts(model, new)
            counts_new, ll_new = expected_counts(model, engine_factory, groups, names)
            obj_new = _objective(model, alpha, ll_new)
            it = Iteration(i, ll, obj, time.perf_counter() - started)
            iterations.append(it)
            if on_iteration is not None:
                on_iteration(it)
            gain = obj_new - obj
            counts, ll, obj = counts_new, ll_new, obj_new
            if gain <= tolerance * max(ticks, 1):
                converged = True
                break
    else:
        # counts only: the fit needs no likelihood (``--evaluate`` computes a held-out one)
        model = with_cpts(model, _maximise(model, counts, alpha))
        ll = obj = None

    unseen = {}
    for n in names:
        seen = counts[n].sum(axis=-1) > 0
        missing = int(seen.size - seen.sum())
        if missing and n in informed:
            unseen[n] = missing
    return LearnResult(model=model, learned=names, kept=kept, ticks=ticks, iterations=iterations, em=em,
                       converged=converged, log_likelihood=ll, objective=obj, warnings=warnings,
                       unseen_rows=unseen)



def forward_sample(model: BayesianNetwork, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` complete assignments drawn from ``model`` (state indices per node), for
    synthetic data and recovery checks."""
    z: dict[str, np.ndarray] = {}
    for name in model.topological_order:
        node = model.node(name)
        rows = node.cpt[tuple(z[p] for p in node.parents)] if node.parents else np.broadcast_to(node.cpt, (n, node.cardinality))
        cum = np.cumsum(rows, axis=1)
        u = rng.random(n)[:, None] * cum[:, -1:]
        z[name] = np.minimum((u >= cum).sum(axis=1), node.cardinality - 1).astype(np.int64)
    return z
