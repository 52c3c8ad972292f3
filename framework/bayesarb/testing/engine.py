"""``check_engine``: a conformance check for :class:`~bayesarb.interfaces.InferenceEngine` plugins.

A plugin author runs it in their own tests::

    from bayesarb.testing import check_engine

    def test_my_engine():
        report = check_engine(MyEngine)          # factory(model, **options) -> engine
        assert report.max_error_polytree <= 1e-5

What it checks, on seeded random networks (small enough to enumerate the joint):

* every node has a marginal, a finite non-negative vector over its states summing to 1;
* hard evidence is respected: an observed node's marginal is its one-hot vector;
* soft evidence (likelihood vectors) gives the posterior that brute force gives;
* on random polytrees every answer agrees with the reference within ``tolerance``
  (1e-5): the exact engine when ``exact_factory`` is given, otherwise this module's own
  enumeration of the joint distribution, which shares no code with any engine;
* on networks with loops an engine that declares ``exact = True`` must agree too; an
  approximate one has its largest error measured and *reported* (not judged);
* ``posteriors_batch`` gives the same rows as ``posteriors`` called row by row;
* evidence of probability zero raises :class:`~bayesarb.errors.ImpossibleEvidenceError`,
  an unknown node or state an :class:`~bayesarb.errors.InputError`;
* temporal (two-slice) networks: an engine that declares ``temporal = True`` must filter
  them — every tick's marginals equal brute-force enumeration of the network unrolled
  over the ticks so far (:func:`brute_force_filter`), and ``reset()`` starts afresh; an
  engine that does not must refuse such a model with an :class:`~bayesarb.errors.InputError`
  (``InferenceEngine.__init__`` does, for an engine that calls it).

A failure raises ``AssertionError`` with a message naming the network, the evidence and
the node. The returned :class:`EngineReport` carries the measured errors.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bayesnet import BayesianNetwork, Evidence, bayesnet_from_dict
from ..errors import ImpossibleEvidenceError, InputError
from ..interfaces import InferenceEngine

__all__ = [
    "check_engine",
    "EngineReport",
    "brute_force_posteriors",
    "random_polytree",
    "random_loopy_network",
    "impossible_evidence_network",
    "sample_assignment",
    "random_temporal_network",
    "brute_force_filter",
    "check_temporal",
]

EngineFactory = Callable[..., InferenceEngine]
MAX_JOINT_SIZE = 1 << 22


# -- independent truth: enumerating the joint ---------------------------------------------


def brute_force_posteriors(model: BayesianNetwork, evidence: Evidence | None = None) -> dict[str, np.ndarray]:
    """Posterior marginals by building the full joint table (small networks only).

    The joint is the product of every CPT, times each soft-evidence likelihood, restricted
    to the hard-evidence states, then normalized. Shares no code with any engine. Raises
    :class:`ImpossibleEvidenceError` when the evidence has probability zero and
    ``ValueError`` when the joint would have more than 2**22 entries.
    """
    names = [n.name for n in model.nodes]
    axis = {name: i for i, name in enumerate(names)}
    shape = tuple(n.cardinality for n in model.nodes)
    if math.prod(shape) > MAX_JOINT_SIZE:
        raise ValueError(f"network '{model.name}' is too large to enumerate ({math.prod(shape)} joint states)")
    hard, soft = model.encode_evidence(evidence)
    joint = np.ones(shape, dtype=np.float64)
    for node in model.nodes:
        axes = [axis[p] for p in node.parents] + [axis[node.name]]
        # Put the CPT's axes in model order, then broadcast it over the others.
        order = np.argsort(axes)
        table = np.transpose(node.cpt, order)
        view = [1] * len(shape)
        for a in axes:
            view[a] = shape[a]
        joint = joint * table.reshape(view)
    for name, likelihood in soft.items():
        view = [1] * len(shape)
        view[axis[name]] = shape[axis[name]]
        joint = joint * np.asarray(likelihood, dtype=np.float64).reshape(view)
    for name, state in hard.items():
        keep = np.zeros(shape[axis[name]])
        keep[state] = 1.0
        view = [1] * len(shape)
        view[axis[name]] = shape[axis[name]]
        joint = joint * keep.reshape(view)
    total = float(joint.sum())
    if not total > 0:
        raise ImpossibleEvidenceError(f"the evidence has probability zero under network '{model.name}'")
    out: dict[str, np.ndarray] = {}
    for name in names:
        others = tuple(a for a in range(len(shape)) if a != axis[name])
        out[name] = joint.sum(axis=others) / total
    return out


# -- random models ------------------------------------------------------------------------------


def _random_cpt(rng: np.random.Generator, parent_cards: Sequence[int], card: int) -> list[Any]:
    # Dirichlet(1) rows, floored so no row has an exact zero (evidence stays possible).
    rows = rng.dirichlet(np.ones(card), size=tuple(parent_cards) or None)
    rows = np.maximum(rows, 0.02)
    rows = rows / rows.sum(axis=-1, keepdims=True)
    return rows.tolist()


def _cardinality(rng: np.random.Generator, max_states: int, one_state: bool) -> int:
    if one_state and rng.random() < 0.08:
        return 1
    return int(rng.integers(2, max_states + 1))


def _network(
    name: str, parents: Mapping[int, Sequence[int]], cards: Sequence[int], rng: np.random.Generator
) -> BayesianNetwork:
    nodes = []
    for i in range(len(cards)):
        ps = list(parents.get(i, ()))
        nodes.append({
            "name": f"n{i}",
            "states": [f"s{j}" for j in range(cards[i])],
            "parents": [f"n{p}" for p in ps],
            "cpt": _random_cpt(rng, [cards[p] for p in ps], cards[i]),
        })
    return bayesnet_from_dict({"name": name, "nodes": nodes})


def random_polytree(
    rng: np.random.Generator, n_nodes: int, max_states: int = 3, *, one_state: bool = True, name: str = "polytree"
) -> BayesianNetwork:
    """A random polytree: a random tree whose edges get random directions.

    Nodes are ``n0..``, states ``s0..``; with ``one_state`` a few nodes have one state.
    A node has at most three parents.
    """
    cards = [_cardinality(rng, max_states, one_state) for _ in range(n_nodes)]
    parents: dict[int, list[int]] = {i: [] for i in range(n_nodes)}
    for child in range(1, n_nodes):
        other = int(rng.integers(0, child))
        # Orient the tree edge at random; a node keeps at most three parents.
        if rng.random() < 0.5 and len(parents[child]) < 3:
            parents[child].append(other)
        elif len(parents[other]) < 3:
            parents[other].append(child)
        else:
            parents[child].append(other)
    return _network(name, parents, cards, rng)


def random_loopy_network(
    rng: np.random.Generator, n_nodes: int, max_states: int = 3, *, name: str = "loopy"
) -> BayesianNetwork:
    """A random DAG with at least one undirected loop (a node with two linked parents)."""
    if n_nodes < 3:
        raise ValueError("a loopy network needs at least three nodes")
    cards = [_cardinality(rng, max_states, False) for _ in range(n_nodes)]
    parents: dict[int, list[int]] = {0: [], 1: [0], 2: [0, 1]}  # the loop n0-n1-n2
    for child in range(3, n_nodes):
        k = int(rng.integers(1, 3))
        parents[child] = sorted(int(p) for p in rng.choice(child, size=min(k, child), replace=False))
    # Shuffle parent order so CPT axes are not always sorted.
    for child, ps in parents.items():
        rng.shuffle(ps)
    return _network(name, parents, cards, rng)


def impossible_evidence_network() -> tuple[BayesianNetwork, Evidence]:
    """A two-node network and hard evidence that has probability zero.

    ``b`` copies ``a`` exactly, so observing ``a=on, b=off`` is impossible.
    """
    model = bayesnet_from_dict({
        "name": "copy",
        "nodes": [
            {"name": "a", "states": ["on", "off"], "cpt": [0.3, 0.7]},
            {"name": "b", "states": ["on", "off"], "parents": ["a"], "cpt": [[1.0, 0.0], [0.0, 1.0]]},
            {"name": "c", "states": ["x", "y", "z"], "parents": ["b"], "cpt": [[0.2, 0.3, 0.5], [0.6, 0.3, 0.1]]},
        ],
    })
    return model, Evidence(hard={"a": "on", "b": "off"})


def sample_assignment(model: BayesianNetwork, rng: np.random.Generator) -> dict[str, int]:
    """One ancestral sample (state index per node): evidence drawn from it is possible."""
    import networkx as nx

    out: dict[str, int] = {}
    for name in nx.topological_sort(model.graph):
        node = model.node(name)
        row = node.cpt[tuple(out[p] for p in node.parents)]
        out[name] = int(rng.choice(node.cardinality, p=row / row.sum()))
    return out


def random_temporal_network(
    rng: np.random.Generator, n_carried: int = 2, n_observed: int = 1, max_states: int = 3,
    name: str = "temporal",
) -> BayesianNetwork:
    """A random two-slice network: ``n_carried`` carried nodes ``c0..`` (each with its own
    previous tick, maybe another's, and maybe an earlier carried node of the same tick
    as parents) and ``n_observed`` nodes ``o0..`` with carried parents of the same tick."""
    cards = {f"c{i}": int(rng.integers(2, max_states + 1)) for i in range(n_carried)}
    cards.update({f"o{j}": int(rng.integers(2, max_states + 1)) for j in range(n_observed)})
    nodes: list[dict[str, Any]] = []
    for i in range(n_carried):
        ps = [f"c{i}@prev"]
        ps += [f"c{k}@prev" for k in range(n_carried) if k != i and rng.random() < 0.5]
        ps += [f"c{k}" for k in range(i) if rng.random() < 0.5]
        pcards = [cards[p.split("@")[0]] for p in ps]
        nodes.append({"name": f"c{i}", "states": [f"s{j}" for j in range(cards[f"c{i}"])], "parents": ps,
                      "cpt": _random_cpt(rng, pcards, cards[f"c{i}"])})
    for j in range(n_observed):
        ps = [f"c{k}" for k in range(n_carried) if rng.random() < 0.7] or ["c0"]
        nodes.append({"name": f"o{j}", "states": [f"s{k}" for k in range(cards[f"o{j}"])], "parents": ps,
                      "cpt": _random_cpt(rng, [cards[p] for p in ps], cards[f"o{j}"])})
    initial = {f"c{i}": _random_cpt(rng, [], cards[f"c{i}"]) for i in range(n_carried) if rng.random() < 0.7}
    return bayesnet_from_dict({"name": name, "temporal": {"carried": [f"c{i}" for i in range(n_carried)],
                                                          "initial": initial}, "nodes": nodes})


def brute_force_filter(model: BayesianNetwork, rows: Sequence[Evidence | None]) -> list[dict[str, np.ndarray]]:
    """Per tick t, the marginals of the slice's nodes given the evidence of ticks 0..t:
    brute-force enumeration of the network unrolled over t+1 ticks
    (:func:`bayesarb.temporal.unroll`). Shares no code with any engine."""
    from ..temporal import unroll

    out = []
    for t in range(len(rows)):
        hard: dict[str, Any] = {}
        soft: dict[str, Any] = {}
        for k, ev in enumerate(rows[: t + 1]):
            if ev is None:
                continue
            hard.update({f"{n}#{k}": v for n, v in ev.hard.items()})
            soft.update({f"{n}#{k}": v for n, v in ev.soft.items()})
        post = brute_force_posteriors(unroll(model, t + 1), Evidence(hard=hard, soft=soft))
        out.append({n.name: post[f"{n.name}#{t}"] for n in model.slice_nodes})
    return out


def _temporal_rows(model: BayesianNetwork, rng: np.random.Generator, ticks: int) -> list[Evidence | None]:
    """Evidence per tick: soft on the observed nodes, now and then hard on a node (a
    state of positive probability: random CPTs have no zeros), now and then none."""
    rows: list[Evidence | None] = []
    names = [n.name for n in model.slice_nodes]
    for _ in range(ticks):
        r = rng.random()
        if r < 0.1:
            rows.append(None)
            continue
        soft = {n: rng.uniform(0.05, 1.0, size=model.node(n).cardinality).tolist()
                for n in names if n.startswith("o") and rng.random() < 0.8}
        hard = {}
        if r > 0.8:
            n = str(rng.choice([x for x in names if x not in soft]))
            hard[n] = model.node(n).states[int(rng.integers(model.node(n).cardinality))]
        rows.append(Evidence(hard=hard, soft=soft))
    return rows


def check_temporal(
    engine_factory: EngineFactory, *, seed: int = 0, n_networks: int = 3, ticks: int = 6,
    tolerance: float = 1e-9, networks: Iterable[BayesianNetwork] = (),
) -> float:
    """Filter random temporal networks for ``ticks`` ticks, twice (the second after
    ``reset()``), against :func:`brute_force_filter`; return the largest |error|.
    Raises ``AssertionError`` naming the network, the tick and the node."""
    rng = np.random.default_rng(seed)
    # slices of at most 8 joint states keep the unrolled joint enumerable over 6 ticks
    shapes = [(2, 1, 2), (1, 1, 3), (1, 2, 2)]
    models = [random_temporal_network(rng, *shapes[i % len(shapes)], name=f"temporal{i}")
              for i in range(n_networks)]
    models.extend(networks)
    worst = 0.0
    for model in models:
        engine = engine_factory(model)
        rows = _temporal_rows(model, rng, ticks)
        want = brute_force_filter(model, rows)
        for attempt in ("first run", "after reset()"):
            engine.reset()
            for t, ev in enumerate(rows):
                got = engine.posteriors(ev)
                missing = [n.name for n in model.slice_nodes if n.name not in got]
                assert not missing, f"temporal network '{model.name}' tick {t}: no marginal for {missing}"
                err, node = _max_diff({k: got[k] for k in want[t]}, want[t])
                worst = max(worst, err)
                assert err <= tolerance, (
                    f"temporal network '{model.name}', {attempt}, tick {t}: marginal of '{node}' differs from "
                    f"brute-force enumeration of the unrolled network by {err:.3g} (> {tolerance:g}) with "
                    f"{_describe(ev)}: got {np.asarray(got[node]).tolist()}, want {want[t][node].tolist()}")
    return worst


# -- the report -------------------------------------------------------------------------------


@dataclass
class EngineReport:
    """What :func:`check_engine` measured.

    ``max_error_polytree`` and ``max_error_loopy`` are the largest absolute differences
    from ``reference`` over every marginal of every query; ``checks`` lists what passed.
    """

    engine: str
    exact: bool
    reference: str
    max_error_polytree: float = 0.0
    max_error_loopy: float = 0.0
    max_batch_difference: float = 0.0
    #: largest |error| of a temporal engine's filtered marginals (``None``: not temporal)
    max_error_temporal: float | None = None
    networks: int = 0
    queries: int = 0
    checks: list[str] = field(default_factory=list)

    def summary(self) -> str:
        kind = "exact" if self.exact else "approximate"
        return (
            f"engine '{self.engine}' ({kind}) vs {self.reference}: {self.networks} networks, "
            f"{self.queries} queries; max |error| polytrees {self.max_error_polytree:.2e}, "
            f"loopy {self.max_error_loopy:.2e}; batch vs rows {self.max_batch_difference:.2e}"
        )


# -- the check ------------------------------------------------------------------------------------


def _describe(evidence: Evidence | None) -> str:
    if not evidence:
        return "no evidence"
    parts = [f"{n}={s}" for n, s in evidence.hard.items()]
    parts += [f"{n}~[{', '.join(f'{float(v):.3g}' for v in l)}]" for n, l in evidence.soft.items()]
    return ", ".join(parts)


def _check_marginals(
    model: BayesianNetwork, post: Mapping[str, Any], where: str, evidence: Evidence | None
) -> dict[str, np.ndarray]:
    missing = [n.name for n in model.nodes if n.name not in post]
    assert not missing, f"{where}: no marginal for node(s) {missing} ({_describe(evidence)})"
    out = {}
    for node in model.nodes:
        p = np.asarray(post[node.name], dtype=np.float64)
        assert p.shape == (node.cardinality,), (
            f"{where}: marginal of '{node.name}' has shape {p.shape}, expected ({node.cardinality},)"
        )
        assert np.all(np.isfinite(p)) and np.all(p >= -1e-12), (
            f"{where}: marginal of '{node.name}' is not a probability vector: {p.tolist()} ({_describe(evidence)})"
        )
        assert abs(p.sum() - 1.0) <= 1e-6, (
            f"{where}: marginal of '{node.name}' sums to {p.sum():.9g}, not 1 ({_describe(evidence)})"
        )
        out[node.name] = p
    if evidence is not None:
        for name, state in evidence.hard.items():
            k = model.state_index(name, state)
            onehot = np.eye(model.node(name).cardinality)[k]
            assert np.allclose(out[name], onehot, atol=1e-9), (
                f"{where}: hard evidence {name}={state} not respected: marginal {out[name].tolist()}"
            )
    return out


def _max_diff(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray]) -> tuple[float, str]:
    worst, node = 0.0, ""
    for name in a:
        d = float(np.max(np.abs(np.asarray(a[name]) - np.asarray(b[name]))))
        if d > worst:
            worst, node = d, name
    return worst, node


def _evidence_rows(
    model: BayesianNetwork, rng: np.random.Generator, n_rows: int
) -> list[Evidence]:
    """Rows with one pattern: hard evidence on one or two nodes (from ancestral samples,
    so always possible), soft evidence on one or two other nodes."""
    names = [n.name for n in model.nodes]
    chosen = list(rng.permutation(names))
    n_hard = int(rng.integers(1, 3))
    hard_nodes = chosen[:n_hard]
    soft_nodes = chosen[n_hard:n_hard + int(rng.integers(1, 3))]
    rows = []
    for _ in range(n_rows):
        sample = sample_assignment(model, rng)
        hard = {n: model.node(n).states[sample[n]] for n in hard_nodes}
        soft = {n: rng.uniform(0.05, 1.0, size=model.node(n).cardinality).tolist() for n in soft_nodes}
        rows.append(Evidence(hard=hard, soft=soft))
    return rows


def check_engine(
    engine_factory: EngineFactory,
    *,
    exact_factory: EngineFactory | None = None,
    seed: int = 0,
    n_polytrees: int = 3,
    n_loopy: int = 2,
    n_nodes: Sequence[int] = (4, 8),
    n_rows: int = 4,
    tolerance: float = 1e-5,
    name: str | None = None,
    networks: Iterable[BayesianNetwork] = (),
) -> EngineReport:
    """Check an InferenceEngine factory for conformance; return the measured errors.

    ``engine_factory(model)`` must build an engine for a :class:`BayesianNetwork` (a
    registered factory, a class, or ``functools.partial`` with options).
    ``exact_factory`` is the reference (for example the ``exact`` engine); without it the
    built-in enumeration of the joint is the reference. ``n_nodes`` is the (min, max)
    size of the random networks; ``networks`` adds your own (treated as loopy unless
    they are polytrees). Raises ``AssertionError`` on the first failure.
    """
    import networkx as nx

    rng = np.random.default_rng(seed)
    lo, hi = int(n_nodes[0]), int(n_nodes[1])
    models: list[BayesianNetwork] = []
    for i in range(n_polytrees):
        models.append(random_polytree(rng, int(rng.integers(lo, hi + 1)), name=f"polytree{i}"))
    for i in range(n_loopy):
        models.append(random_loopy_network(rng, int(rng.integers(max(lo, 3), hi + 1)), name=f"loopy{i}"))
    models.extend(networks)

    report: EngineReport | None = None
    for model in models:
        engine = engine_factory(model)
        assert isinstance(engine, InferenceEngine), (
            f"factory returned {type(engine).__name__}, not an InferenceEngine"
        )
        exact = getattr(engine, "exact", None)
        assert isinstance(exact, bool), f"engine attribute 'exact' must be a bool, got {exact!r}"
        if report is None:
            report = EngineReport(
                engine=name or getattr(engine, "name", "") or type(engine).__name__,
                exact=exact,
                reference="exact engine" if exact_factory else "brute-force enumeration",
            )
        reference_engine = exact_factory(model) if exact_factory else None

        def reference(ev: Evidence | None) -> dict[str, np.ndarray]:
            if reference_engine is not None:
                return {k: np.asarray(v) for k, v in reference_engine.posteriors(ev).items()}
            return brute_force_posteriors(model, ev)

        polytree = nx.is_forest(model.graph.to_undirected(as_view=True))
        must_match = polytree or exact
        where_net = f"engine '{report.engine}' on {'polytree' if polytree else 'loopy network'} '{model.name}'"
        rows = _evidence_rows(model, rng, n_rows)
        hard_only = Evidence(hard=dict(rows[0].hard))
        queries: list[Evidence | None] = [None, Evidence(), hard_only, *rows]
        answers = []
        for ev in queries:
            got = _check_marginals(model, engine.posteriors(ev), where_net, ev)
            answers.append(got)
            want = reference(ev)
            err, node = _max_diff(got, want)
            report.queries += 1
            if polytree:
                report.max_error_polytree = max(report.max_error_polytree, err)
            else:
                report.max_error_loopy = max(report.max_error_loopy, err)
            if must_match:
                assert err <= tolerance, (
                    f"{where_net}: marginal of '{node}' differs from the {report.reference} by {err:.3g} "
                    f"(> {tolerance:g}) with {_describe(ev)}: got {got[node].tolist()}, want {want[node].tolist()}"
                )

        batch = model.batch(rows)
        batched = engine.posteriors_batch(batch)
        for model_node in model.nodes:
            arr = np.asarray(batched.get(model_node.name))
            assert arr.shape == (len(rows), model_node.cardinality), (
                f"{where_net}: posteriors_batch gave shape {arr.shape} for '{model_node.name}', "
                f"expected {(len(rows), model_node.cardinality)}"
            )
        for r, ev in enumerate(rows):
            row = {k: np.asarray(batched[k])[r] for k in batched}
            d, node = _max_diff(answers[3 + r], row)
            report.max_batch_difference = max(report.max_batch_difference, d)
            # Loopy belief propagation may stop on a batch-wide criterion, so on loopy
            # networks an approximate engine's batch rows are compared by report only.
            limit = 1e-9 if exact else (tolerance if polytree else math.inf)
            assert d <= limit, (
                f"{where_net}: batch row {r} differs from the single query by {d:.3g} on '{node}' ({_describe(ev)})"
            )
        report.networks += 1
    assert report is not None, "check_engine needs at least one network"
    report.checks += [
        "marginals present and normalized",
        "hard evidence one-hot",
        "soft evidence vs reference",
        f"polytrees within {tolerance:g}",
        "loopy error measured" + (f" and within {tolerance:g}" if report.exact else ""),
        "batch equals row by row",
    ]

    # Zero-probability evidence and unknown names.
    model, impossible = impossible_evidence_network()
    engine = engine_factory(model)
    try:
        engine.posteriors(impossible)
    except ImpossibleEvidenceError:
        pass
    else:
        raise AssertionError(
            f"engine '{report.engine}': evidence of probability zero ({_describe(impossible)}) "
            "did not raise ImpossibleEvidenceError"
        )
    for bad in (Evidence(hard={"nope": "on"}), Evidence(hard={"a": "maybe"}), Evidence(soft={"a": [1.0]})):
        try:
            engine.posteriors(bad)
        except InputError:
            continue
        raise AssertionError(f"engine '{report.engine}': bad evidence ({_describe(bad)}) did not raise an InputError")
    report.checks += ["impossible evidence raises", "unknown names raise"]

    # Temporal networks: filtered exactly by an engine that claims it, refused otherwise.
    claims = bool(getattr(engine, "temporal", False))
    if claims:
        report.max_error_temporal = check_temporal(engine_factory, seed=seed,
                                                   tolerance=1e-9 if report.exact else tolerance)
        report.checks.append("temporal networks filtered as the unrolled network")
    else:
        probe = random_temporal_network(np.random.default_rng(seed), name="temporal-probe")
        try:
            engine_factory(probe)
        except InputError:
            report.checks.append("temporal networks refused")
        else:
            raise AssertionError(
                f"engine '{report.engine}' does not declare temporal = True but accepted the temporal network "
                f"'{probe.name}': it must refuse it (an InputError) rather than answer one tick without the past")
    return report
