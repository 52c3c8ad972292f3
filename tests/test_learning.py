"""Learning CPTs (``bayesarb.learning``) against independent truth.

The oracle below enumerates the full joint table of a small network, multiplies in
each row's evidence (one-hot for hard, the likelihood vector for soft) and sums: the
log-likelihood of a row and its posterior family tables, with nothing shared with the
learner or the engine. EM's objective must never decrease, and on data sampled from a
known random network the learned CPTs must approach the true ones as the sample grows.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.bayesnet import BayesianNetwork, EvidenceBatch, Node
from bayesarb.learning import Prior, expected_counts, forward_sample, learn, pseudo_counts, with_cpts
from bayesarb_exact.engine import ExactEngine

# -- random networks and data --------------------------------------------------------------


def random_network(rng: np.random.Generator, n_nodes: int, max_parents: int = 2, cards: tuple[int, ...] = (2, 3),
                   floor: float = 0.0, window: int | None = None) -> BayesianNetwork:
    """Nodes x0, x1, ... with parents drawn among the earlier nodes (among the last
    ``window`` of them if given, which keeps the junction tree's cliques small)."""
    nodes = []
    card_of = []
    for i in range(n_nodes):
        k = int(rng.choice(cards))
        lo = 0 if window is None else max(0, i - window)
        n_par = int(rng.integers(0, min(i - lo, max_parents) + 1))
        parents = sorted(rng.choice(np.arange(lo, i), size=n_par, replace=False).tolist()) if n_par else []
        shape = tuple(card_of[p] for p in parents) + (k,)
        cpt = rng.dirichlet(np.ones(k), size=shape[:-1]) if parents else rng.dirichlet(np.ones(k))
        cpt = floor / k + (1 - floor) * cpt
        nodes.append(Node(f"x{i}", tuple(f"s{j}" for j in range(k)), tuple(f"x{p}" for p in parents), cpt))
        card_of.append(k)
    return BayesianNetwork(nodes, name="random")


def uniform_like(model: BayesianNetwork) -> BayesianNetwork:
    return with_cpts(model, {n.name: np.full(n.cpt.shape, 1.0 / n.cardinality) for n in model.nodes})


def observation_likelihood(states: np.ndarray, k: int, rng: np.random.Generator, accuracy: float = 0.8) -> np.ndarray:
    """Soft evidence from a noisy sensor: it reports the true state with probability
    ``accuracy``, another state otherwise; λ(x) = P(report | x)."""
    n = states.size
    wrong = rng.integers(1, k, size=n)
    report = np.where(rng.random(n) < accuracy, states, (states + wrong) % k)
    other = (1 - accuracy) / (k - 1)
    return np.where(np.arange(k)[None, :] == report[:, None], accuracy, other)


def make_groups(model: BayesianNetwork, z: dict[str, np.ndarray], patterns: list[tuple[list[str], list[str]]],
                rng: np.random.Generator) -> list[EvidenceBatch]:
    """Rows split at random (independently of their values) into evidence patterns, each
    ``(soft nodes, hidden nodes)``; every other node is hard evidence. Soft evidence
    comes from :func:`observation_likelihood`."""
    n = next(iter(z.values())).size
    which = rng.integers(0, len(patterns), size=n)
    groups = []
    for g, (soft, hidden) in enumerate(patterns):
        rows = np.flatnonzero(which == g)
        hard = {v: z[v][rows] for v in model.node_names if v not in soft and v not in hidden}
        lam = {v: observation_likelihood(z[v][rows], model.node(v).cardinality, rng) for v in soft}
        groups.append(EvidenceBatch(hard, lam, int(rows.size)))
    return groups


# -- the oracle ------------------------------------------------------------------------------


def joint_table(model: BayesianNetwork) -> np.ndarray:
    cards = [n.cardinality for n in model.nodes]
    joint = np.ones(cards)
    for i, node in enumerate(model.nodes):
        axes = [model.index[p] for p in node.parents] + [i]
        shape = [1] * len(cards)
        for a in axes:
            shape[a] = cards[a]
        joint = joint * np.transpose(node.cpt, np.argsort(axes)).reshape(shape)
    return joint


def oracle(model: BayesianNetwork, groups: list[EvidenceBatch]) -> tuple[float, dict[str, np.ndarray]]:
    """Σ log P(e_row) and Σ P(family | e_row) per node, row by row."""
    joint = joint_table(model)
    cards = joint.shape
    nv = len(cards)
    total = 0.0
    fam = {n.name: np.zeros(n.cpt.shape) for n in model.nodes}
    for b in groups:
        for r in range(b.size):
            t = joint.copy()
            for name, arr in b.hard.items():
                i = model.index[name]
                lam = np.zeros(cards[i])
                lam[arr[r]] = 1.0
                t = t * lam.reshape([cards[i] if a == i else 1 for a in range(nv)])
            for name, arr in b.soft.items():
                i = model.index[name]
                t = t * arr[r].reshape([cards[i] if a == i else 1 for a in range(nv)])
            z = t.sum()
            total += math.log(z)
            post = t / z
            for node in model.nodes:
                axes = [model.index[p] for p in node.parents] + [model.index[node.name]]
                m = post.sum(axis=tuple(a for a in range(nv) if a not in axes))
                # m's axes are in ascending variable order; bring them to the CPT's order
                order = sorted(axes)
                fam[node.name] += np.transpose(m, [order.index(a) for a in axes])
    return total, fam


def random_rows(model: BayesianNetwork, rng: np.random.Generator, n_rows: int, n_patterns: int) -> list[EvidenceBatch]:
    z = forward_sample(model, n_rows * n_patterns, rng)
    groups = []
    for g in range(n_patterns):
        sl = slice(g * n_rows, (g + 1) * n_rows)
        hard, soft = {}, {}
        for node in model.nodes:
            u = rng.random()
            if u < 0.4:
                hard[node.name] = z[node.name][sl]
            elif u < 0.7:
                soft[node.name] = rng.random((n_rows, node.cardinality)) + 0.01
        groups.append(EvidenceBatch(hard, soft, n_rows))
    return groups


# -- tests -----------------------------------------------------------------------------------


@settings(max_examples=25)
@given(seed=st.integers(0, 2**32 - 1), n_nodes=st.integers(2, 7))
def test_expected_counts_and_log_likelihood_match_enumeration(seed: int, n_nodes: int) -> None:
    rng = np.random.default_rng(seed)
    model = random_network(rng, n_nodes, max_parents=3, floor=0.05)
    groups = random_rows(model, rng, n_rows=4, n_patterns=3)
    counts, ll = expected_counts(model, ExactEngine, groups, model.node_names)
    want_ll, _ = oracle(model, groups)
    assert math.isclose(ll, want_ll, rel_tol=1e-9, abs_tol=1e-9)
    # a node none of whose descendants (itself included) has evidence in a row is barren
    # there: its CPT does not change P(e), and the learner leaves those rows out
    for name in model.node_names:
        informing = [b for b in groups if (set(b.hard) | set(b.soft)) & ({name} | nx.descendants(model.graph, name))]
        want = oracle(model, informing)[1][name] if informing else np.zeros(model.node(name).cpt.shape)
        np.testing.assert_allclose(counts[name], want, rtol=1e-9, atol=1e-9)


def test_bde_pseudo_counts_are_the_starting_joint() -> None:
    rng = np.random.default_rng(7)
    model = random_network(rng, 5, max_parents=2)
    alpha = pseudo_counts(model, ExactEngine, model.node_names, Prior(ess=3.0, mean="network"))
    _, fam = oracle(model, [EvidenceBatch({}, {}, 1)])
    for name in model.node_names:
        np.testing.assert_allclose(alpha[name], 3.0 * fam[name], rtol=1e-12, atol=1e-14)
        assert math.isclose(alpha[name].sum(), 3.0)
    u = pseudo_counts(model, ExactEngine, ["x0"], Prior(ess=4.0, mean="uniform"))["x0"]
    np.testing.assert_allclose(u, 4.0 / u.size)


@settings(max_examples=8)
@given(seed=st.integers(0, 2**32 - 1), n_nodes=st.integers(3, 8), ess=st.sampled_from([0.0, 2.0]))
def test_em_objective_never_decreases(seed: int, n_nodes: int, ess: float) -> None:
    rng = np.random.default_rng(seed)
    truth = random_network(rng, n_nodes, floor=0.1)
    z = forward_sample(truth, 200, rng)
    names = truth.node_names
    soft = [v for v in names if rng.random() < 0.3] or [names[-1]]
    hidden = [v for v in names if v not in soft and rng.random() < 0.3]
    groups = make_groups(truth, z, [(soft, []), (soft, hidden)], rng)
    start = with_cpts(truth, {n.name: _random_rows(rng, n.cpt.shape) for n in truth.nodes})
    seen = []
    result = learn(start, groups, ExactEngine, prior=Prior(ess, "uniform"), max_iterations=15, tolerance=0.0,
                   on_iteration=seen.append)
    objective = [it.objective for it in seen] + [result.objective]
    assert len(objective) >= 2
    for a, b in zip(objective, objective[1:]):
        assert b >= a - 1e-9 * abs(a)
    if ess == 0:
        ll = [it.log_likelihood for it in seen] + [result.log_likelihood]
        for a, b in zip(ll, ll[1:]):
            assert b >= a - 1e-9 * abs(a)


def _random_rows(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return 0.2 / shape[-1] + 0.8 * rng.dirichlet(np.ones(shape[-1]), size=shape[:-1])


def weighted_tv(truth: BayesianNetwork, learned: BayesianNetwork, z: dict[str, np.ndarray], name: str) -> float:
    """Σ_u P̂(u) · TV(θ_true(·|u), θ_learned(·|u)), with P̂ the parent configurations'
    frequencies in the complete sample."""
    node = truth.node(name)
    if not node.parents:
        return 0.5 * float(np.abs(node.cpt - learned.node(name).cpt).sum())
    cards = node.cpt.shape[:-1]
    idx = np.ravel_multi_index(tuple(z[p] for p in node.parents), cards)
    freq = np.bincount(idx, minlength=int(np.prod(cards))).reshape(cards) / idx.size
    tv = 0.5 * np.abs(node.cpt - learned.node(name).cpt).sum(axis=-1)
    return float((freq * tv).sum())


RECOVERY_SIZES = (300, 4000)
RECOVERY_TOLERANCE = 0.06


@settings(max_examples=4)
@given(seed=st.integers(0, 2**32 - 1), n_nodes=st.integers(5, 30))
def test_learned_cpts_converge_to_the_true_ones(seed: int, n_nodes: int) -> None:
    """Data from a random network (5-30 nodes): half the rows fully observed, a quarter
    with three nodes seen only through a noisy sensor (80% right: soft evidence), a quarter
    with those soft and three more nodes hidden. Every CPT is learned from uniform ones;
    at 4,000 rows each node's error (total variation, weighted by how often each parent
    configuration occurs) is at most 0.06, and the errors are smaller than at 300 rows."""
    rng = np.random.default_rng(seed)
    truth = random_network(rng, n_nodes, floor=0.1, window=3)
    names = truth.node_names
    soft = [str(v) for v in rng.choice(names, size=min(3, n_nodes // 4), replace=False)]
    hidden = [str(v) for v in rng.choice([v for v in names if v not in soft], size=3, replace=False)]
    errors = []
    for n in RECOVERY_SIZES:
        data_rng = np.random.default_rng([seed, n])
        z = forward_sample(truth, n, data_rng)
        groups = make_groups(truth, z, [([], []), ([], []), (soft, []), (soft, hidden)], data_rng)
        result = learn(uniform_like(truth), groups, ExactEngine, prior=Prior(1.0, "uniform"), max_iterations=100,
                       tolerance=1e-5)
        errors.append({v: weighted_tv(truth, result.model, z, v) for v in names})
    small, big = errors
    worst = max(big, key=big.get)
    assert big[worst] <= RECOVERY_TOLERANCE, (worst, big[worst])
    assert sum(big.values()) < sum(small.values())
