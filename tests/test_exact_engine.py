"""The exact engine against brute-force enumeration of the joint distribution.

The enumerator below multiplies every CPT, broadcast to the full joint table, by the
evidence likelihoods and sums: no elimination order, no junction tree, nothing shared
with the engine.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.bayesnet import BayesianNetwork, Evidence, EvidenceBatch, bayesnet_from_dict
from bayesarb.errors import EvidenceError, ImpossibleEvidenceError, UnknownNameError
from bayesarb_exact.engine import ExactEngine

TOL = 1e-9
MAX_JOINT = 20_000


def brute_force(model: BayesianNetwork, hard: dict, soft: dict) -> tuple[dict[str, np.ndarray], float]:
    """Posterior marginals and P(evidence) by enumerating the joint table."""
    cards = [n.cardinality for n in model.nodes]
    n_vars = len(cards)
    joint = np.ones(cards)
    for i, node in enumerate(model.nodes):
        axes = [model.index[p] for p in node.parents] + [i]
        shape = [1] * n_vars
        for a in axes:
            shape[a] = cards[a]
        joint = joint * np.transpose(node.cpt, np.argsort(axes)).reshape(shape)
    for name, state in hard.items():
        i = model.index[name]
        lam = np.zeros(cards[i])
        lam[model.node(name).states.index(state)] = 1.0
        joint = joint * lam.reshape([cards[i] if a == i else 1 for a in range(n_vars)])
    for name, vec in soft.items():
        i = model.index[name]
        joint = joint * np.asarray(vec, float).reshape([cards[i] if a == i else 1 for a in range(n_vars)])
    z = float(joint.sum())
    marg = {}
    for i, node in enumerate(model.nodes):
        m = joint.sum(axis=tuple(a for a in range(n_vars) if a != i))
        marg[node.name] = m / z if z > 0 else m
    return marg, z


def _row(rng: np.random.Generator, k: int, zeros: float, tiny: float) -> list[float]:
    v = rng.random(k) + 0.05
    if zeros:
        v[rng.random(k) < zeros] = 0.0
        if not v.any():
            v[rng.integers(k)] = 1.0
    if tiny and rng.random() < tiny:
        v[rng.integers(k)] = 1e-12 * v.sum()  # near-deterministic
    return (v / v.sum()).tolist()


def random_network(seed: int, n: int, max_parents: int, zeros: float, tiny: float) -> BayesianNetwork:
    rng = np.random.default_rng(seed)
    cards: list[int] = []
    for _ in range(n):
        k = int(rng.integers(2, 5))
        while k > 2 and np.prod(cards + [k]) > MAX_JOINT:
            k -= 1
        if np.prod(cards + [k]) > MAX_JOINT:
            break
        cards.append(k)
    nodes = []
    for i, k in enumerate(cards):
        m = int(rng.integers(0, min(max_parents, i) + 1))
        parents = sorted(rng.choice(i, m, replace=False).tolist()) if m else []
        shape = [cards[p] for p in parents]

        def nest(depth: int) -> list:
            if depth == len(shape):
                return _row(rng, k, zeros, tiny)
            return [nest(depth + 1) for _ in range(shape[depth])]

        nodes.append({"name": f"x{i}", "states": [f"s{j}" for j in range(k)],
                      "parents": [f"x{p}" for p in parents], "cpt": nest(0)})
    return bayesnet_from_dict({"name": f"random{seed}", "nodes": nodes})


def random_evidence(model: BayesianNetwork, rng: np.random.Generator, p_hard: float, p_soft: float,
                    soft_zeros: float) -> tuple[dict, dict]:
    hard, soft = {}, {}
    for node in model.nodes:
        u = rng.random()
        if u < p_hard:
            hard[node.name] = node.states[int(rng.integers(node.cardinality))]
        elif u < p_hard + p_soft:
            v = rng.random(node.cardinality) * float(rng.choice([1e-3, 1.0, 50.0]))
            v[rng.random(node.cardinality) < soft_zeros] = 0.0
            if not v.any():
                v[0] = 0.7
            soft[node.name] = v.tolist()
    return hard, soft


networks = st.builds(
    lambda seed, n, mp, zeros, tiny: (seed, random_network(seed, n, mp, zeros, tiny)),
    st.integers(0, 2**31), st.integers(1, 12), st.integers(0, 3),
    st.sampled_from([0.0, 0.0, 0.2, 0.5]), st.sampled_from([0.0, 0.3]),
)


def check_against_brute_force(engine: ExactEngine, model: BayesianNetwork, hard: dict, soft: dict) -> None:
    truth, z = brute_force(model, hard, soft)
    ev = Evidence(hard=hard, soft=soft)
    if z == 0.0:
        with pytest.raises(ImpossibleEvidenceError, match="probability zero"):
            engine.posteriors(ev)
        return
    post = engine.posteriors(ev)
    assert set(post) == set(model.node_names)
    for name, p in post.items():
        assert np.all(np.isfinite(p))
        np.testing.assert_allclose(p, truth[name], atol=TOL, rtol=0, err_msg=name)
    for name, state in hard.items():
        onehot = np.zeros(model.node(name).cardinality)
        onehot[model.node(name).states.index(state)] = 1.0
        assert np.array_equal(post[name], onehot)


@given(networks, st.integers(0, 2**31), st.sampled_from([1, 16, 64, 4096]),
       st.floats(0, 0.6), st.floats(0, 0.6), st.sampled_from([0.0, 0.3]))
def test_matches_brute_force(net, ev_seed, merge_limit, p_hard, p_soft, soft_zeros):
    _, model = net
    engine = ExactEngine(model, merge_limit=merge_limit)
    rng = np.random.default_rng(ev_seed)
    for _ in range(3):
        hard, soft = random_evidence(model, rng, p_hard, min(p_soft, 1 - p_hard), soft_zeros)
        check_against_brute_force(engine, model, hard, soft)


@settings(max_examples=30)
@given(networks, st.integers(0, 2**31), st.integers(1, 9))
def test_batch_equals_row_by_row(net, ev_seed, n_rows):
    _, model = net
    engine = ExactEngine(model)
    rng = np.random.default_rng(ev_seed)
    hard0, soft0 = random_evidence(model, rng, 0.3, 0.4, 0.3)
    rows = []
    for _ in range(n_rows):  # the same pattern, new states and likelihoods
        hard = {k: model.node(k).states[int(rng.integers(model.node(k).cardinality))] for k in hard0}
        soft = {k: (rng.random(len(v)) + (rng.random(len(v)) < 0.5)).tolist() for k, v in soft0.items()}
        rows.append(Evidence(hard=hard, soft=soft))
    batch = model.batch(rows)
    dead = [i for i, r in enumerate(rows) if brute_force(model, dict(r.hard), dict(r.soft))[1] == 0.0]
    if dead:
        with pytest.raises(ImpossibleEvidenceError) as info:
            engine.posteriors_batch(batch)
        assert info.value.rows == dead
        assert ", ".join(map(str, dead)) in str(info.value)
        return
    out = engine.posteriors_batch(batch)
    for i, r in enumerate(rows):
        single = engine.posteriors(r)
        for name in model.node_names:
            assert out[name].shape == (n_rows, model.node(name).cardinality)
            np.testing.assert_allclose(out[name][i], single[name], atol=1e-12, rtol=0)


def test_large_batch_runs_in_chunks_and_matches():
    model = random_network(7, 10, 3, 0.0, 0.0)
    last = model.node_names[-1]
    engine = ExactEngine(model)
    rng = np.random.default_rng(3)
    n = 2500  # more than one chunk
    batch = EvidenceBatch({last: rng.integers(0, model.node(last).cardinality, n)},
                          {"x0": rng.random((n, model.node("x0").cardinality)) + 0.01}, n)
    out = engine.posteriors_batch(batch)
    for i in (0, 1023, 1024, 2499):
        hard = {last: model.node(last).states[int(batch.hard[last][i])]}
        truth, _ = brute_force(model, hard, {"x0": batch.soft["x0"][i]})
        for name in model.node_names:
            np.testing.assert_allclose(out[name][i], truth[name], atol=TOL, rtol=0)


def _fan_network(k: int, p_obs_given_0: float, p_obs_given_1: float) -> BayesianNetwork:
    nodes = [{"name": "cause", "states": ["a", "b"], "cpt": [0.5, 0.5]}]
    for i in range(k):
        nodes.append({"name": f"c{i}", "states": ["seen", "unseen"], "parents": ["cause"],
                      "cpt": [[p_obs_given_0, 1 - p_obs_given_0], [p_obs_given_1, 1 - p_obs_given_1]]})
    return bayesnet_from_dict({"name": "fan", "nodes": nodes})


def test_underflow_is_not_mistaken_for_impossible_evidence():
    # P(evidence) = 0.5 (2e-12)^40 + 0.5 (1e-12)^40 ~ 1e-469: below the smallest double
    model = _fan_network(40, 2e-12, 1e-12)
    engine = ExactEngine(model)
    ev = Evidence(hard={f"c{i}": "seen" for i in range(40)})
    post = engine.posteriors(ev)
    ratio = 2.0**40
    np.testing.assert_allclose(post["cause"], [ratio / (ratio + 1), 1 / (ratio + 1)], rtol=1e-12)
    out = engine.posteriors_batch(model.batch([ev, ev]))
    np.testing.assert_allclose(out["cause"][1], post["cause"], rtol=1e-12)


def test_impossible_evidence_raises_and_names_the_evidence():
    model = _fan_network(3, 1.0, 0.0)  # c_i = seen  <=>  cause = a
    engine = ExactEngine(model)
    with pytest.raises(ImpossibleEvidenceError, match=r"evidence c0=seen, cause=b has probability zero"):
        engine.posteriors(Evidence(hard={"c0": "seen", "cause": "b"}))
    with pytest.raises(ImpossibleEvidenceError):
        engine.posteriors(Evidence(hard={"c0": "seen"}, soft={"c1": [0.0, 1.0]}))
    rows = [Evidence(hard={"c0": s}, soft={"c1": [0.0, 1.0]}) for s in ("unseen", "seen", "unseen", "seen")]
    with pytest.raises(ImpossibleEvidenceError, match=r"2 of 4 row\(s\): 1, 3") as info:
        engine.posteriors_batch(model.batch(rows))
    assert info.value.rows == [1, 3]


def test_plan_is_compiled_once_per_pattern():
    model = random_network(11, 8, 2, 0.0, 0.0)
    engine = ExactEngine(model)
    a = Evidence(hard={"x1": "s0"}, soft={"x3": [0.2, 0.8] + [0.1] * (model.node("x3").cardinality - 2)})
    b = Evidence(hard={"x1": "s1"}, soft={"x3": [0.9] * model.node("x3").cardinality})
    plan = engine.plan_for(a)
    assert engine.plan_for(b) is plan
    assert engine.plan(hard=["x1"], soft=["x3"]) is plan
    assert engine.plan_for(model.batch([a, b])) is plan
    engine.posteriors(a)
    engine.posteriors(b)
    assert engine.cached_plans == 1
    assert engine.plan_for(Evidence(hard={"x3": "s0"})) is not plan  # a new pattern
    assert engine.cached_plans == 2
    uncached = ExactEngine(model, cache=False)
    assert uncached.plan_for(a) is not uncached.plan_for(a)
    for name, p in uncached.posteriors(a).items():
        np.testing.assert_allclose(p, engine.posteriors(a)[name], atol=1e-15)


def test_bad_evidence_is_reported():
    model = random_network(5, 4, 2, 0.0, 0.0)
    engine = ExactEngine(model)
    with pytest.raises(UnknownNameError, match=r"unknown evidence node 'x9'.*known: x0"):
        engine.posteriors(Evidence(hard={"x9": "s0"}))
    with pytest.raises(UnknownNameError, match="did you mean 's1'"):
        engine.posteriors(Evidence(hard={"x1": "s1x"}))
    with pytest.raises(EvidenceError, match="has 3 values"):
        engine.posteriors(Evidence(soft={"x0": [0.1, 0.2, 0.3] if model.node("x0").cardinality != 3 else [1, 2]}))
    k = model.node("x0").cardinality
    with pytest.raises(EvidenceError, match="non-negative"):
        engine.posteriors(Evidence(soft={"x0": [-1.0] + [1.0] * (k - 1)}))
    with pytest.raises(EvidenceError, match="non-negative"):
        engine.posteriors(Evidence(soft={"x0": [float("nan")] + [1.0] * (k - 1)}))
    with pytest.raises(EvidenceError, match="all zero"):
        engine.posteriors(Evidence(soft={"x0": [0.0] * k}))
    with pytest.raises(EvidenceError, match="both hard and soft"):
        engine.posteriors(Evidence(hard={"x0": "s0"}, soft={"x0": [1.0] * k}))
    with pytest.raises(EvidenceError, match=r"out of range.*row\(s\) 1"):
        engine.posteriors_batch(EvidenceBatch({"x0": np.array([0, 7])}, {}, 2))
    with pytest.raises(EvidenceError, match=r"all zero.*row\(s\) 0"):
        engine.posteriors_batch(EvidenceBatch({}, {"x0": np.zeros((2, k)) + [[0], [1]]}, 2))
    # integer state indices are accepted as hard evidence, booleans are not
    assert engine.posteriors(Evidence(hard={"x0": 1}))["x0"][1] == 1.0
    with pytest.raises(UnknownNameError, match="unknown state"):
        engine.posteriors(Evidence(hard={"x0": True}))


def test_no_evidence_gives_the_priors_and_empty_batch_works():
    model = random_network(21, 9, 3, 0.2, 0.0)
    engine = ExactEngine(model)
    truth, _ = brute_force(model, {}, {})
    for name, p in engine.posteriors().items():
        np.testing.assert_allclose(p, truth[name], atol=TOL)
    out = engine.posteriors_batch(EvidenceBatch({}, {}, 0))
    assert all(v.shape == (0, model.node(k).cardinality) for k, v in out.items())


def test_disconnected_network_and_single_node():
    doc = {"nodes": [
        {"name": "a", "states": ["0", "1"], "cpt": [0.3, 0.7]},
        {"name": "b", "states": ["0", "1", "2"], "cpt": [0.2, 0.3, 0.5]},
        {"name": "c", "states": ["0", "1"], "parents": ["b"], "cpt": [[1, 0], [0.5, 0.5], [0, 1]]},
    ]}
    model = bayesnet_from_dict(doc)
    engine = ExactEngine(model, merge_limit=1)
    check_against_brute_force(engine, model, {"c": "1"}, {"a": [0.9, 0.1]})
    check_against_brute_force(engine, model, {"c": "1", "b": "0"}, {})  # impossible
    single = bayesnet_from_dict({"nodes": [{"name": "x", "states": ["u", "v"], "cpt": [0.25, 0.75]}]})
    np.testing.assert_allclose(ExactEngine(single).posteriors(Evidence(soft={"x": [3, 1]}))["x"], [0.5, 0.5])


def test_registered_through_the_plugin_host():
    from bayesarb.plugins import PluginHost

    host = PluginHost(autoload=True, allow=["exact"])
    item = host.get("engine", "exact")
    assert item.metadata["exact"] is True
    model = random_network(2, 5, 2, 0.0, 0.0)
    engine = item.factory(model)
    assert engine.name == "exact" and engine.exact
    assert engine.metadata["exact"] is True
    with pytest.raises(UnknownNameError, match="did you mean 'merge_limit'"):
        item.factory(model, merge_limt=3)
